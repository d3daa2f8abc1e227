<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- Mitsuba's cube, placed, scaled unevenly and turned by to_world, checkered so that every
         visible face shows its texture coordinates. -->
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.35" y="0.3" z="0.45"/>
            <rotate y="1" angle="35"/>
            <rotate x="1" angle="15"/>
            <translate value="-0.2, 0.45, 0.3"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.85, 0.8, 0.2"/>
                <rgb name="color1" value="0.1, 0.2, 0.7"/>
                <transform name="to_uv">
                    <scale x="3" y="2"/>
                    <translate x="0.25" y="0.1"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <sensor type="perspective">
        <float name="fov" value="34"/>
        <transform name="to_world">
            <lookat origin="1.6, 1.3, 3.2" target="-0.1, 0.4, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="32"/>
            <integer name="height" value="24"/>
            <rfilter type="box"/>
        </film>
    </sensor>
</scene>
