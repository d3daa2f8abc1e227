<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>


    <!-- Mitsuba's disk under a non-uniform scale (an ellipse), tilted and raised, with its
         normal flipped so that its lit, one-sided face is the upper one, checkered so that the
         texture shows Mitsuba's polar uv (u = r, v = φ/2π). -->
    <shape type="disk">
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world">
            <scale x="0.8" y="0.5" z="1"/>
            <rotate x="1" angle="160"/>
            <rotate y="1" angle="25"/>
            <translate value="-0.55, 0.6, 1.1"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.85, 0.8, 0.2"/>
                <rgb name="color1" value="0.1, 0.2, 0.7"/>
                <transform name="to_uv">
                    <scale x="4" y="8"/>
                </transform>
            </texture>
        </bsdf>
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
