<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- A sphere by center, radius and to_world together, checkered so that its texture shows
         Mitsuba's parameterisation (z up in its own, rotated frame), and a small sphere light
         (an area emitter on a sphere, without a BSDF: black, as Mitsuba makes it). -->
    <shape type="sphere">
        <point name="center" x="0.1" y="0.2" z="-0.1"/>
        <float name="radius" value="0.8"/>
        <transform name="to_world">
            <rotate x="1" angle="-60"/>
            <rotate y="1" angle="25"/>
            <scale value="0.6"/>
            <translate value="-0.3, 0.45, 0.2"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.85, 0.8, 0.2"/>
                <rgb name="color1" value="0.1, 0.2, 0.7"/>
                <transform name="to_uv">
                    <scale x="6" y="4"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0.9" y="1.3" z="0.9"/>
        <float name="radius" value="0.15"/>
        <emitter type="area">
            <rgb name="radiance" value="12, 10, 8"/>
        </emitter>
    </shape>

    <sensor type="perspective">
        <float name="fov" value="38"/>
        <transform name="to_world">
            <lookat origin="1.6, 1.3, 3.2" target="-0.1, 0.5, 0" up="0, 1, 0"/>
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
