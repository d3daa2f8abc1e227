<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>


    <!-- Mitsuba's open cylinder by radius, p0, p1 and to_world together, nearly facing the
         camera so that its inside shows through the near end; its normals flipped inwards,
         so that the one-sided checkered BSDF lights the inside (Mitsuba's uv: u = φ/2π in the
         axis's frame, v = height; checks large enough to survive 32 × 24 pixels) and leaves the outside black. -->
    <shape type="cylinder">
        <float name="radius" value="0.22"/>
        <point name="p0" x="-0.25" y="-0.12" z="-0.25"/>
        <point name="p1" x="0.2" y="0.12" z="0.35"/>
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world">
            <rotate y="1" angle="10"/>
            <scale value="1.6"/>
            <translate value="-0.45, 0.5, 1.3"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.85, 0.8, 0.2"/>
                <rgb name="color1" value="0.1, 0.2, 0.7"/>
                <transform name="to_uv">
                    <scale x="2" y="2"/>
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
