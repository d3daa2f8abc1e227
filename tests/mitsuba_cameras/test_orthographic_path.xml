<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- Every orthographic parameter off its default: to_world with an x, y and z scale
         (view 2·2.2 across, 2·1.8/aspect up; the z scale moves the near plane to 0.5·0.6),
         near_clip, and a far_clip that cuts the far ground away. -->
    <sensor type="orthographic">
        <float name="near_clip" value="0.6"/>
        <float name="far_clip" value="7.5"/>
        <transform name="to_world">
            <scale x="2.2" y="1.8" z="0.5"/>
            <lookat origin="3, 3.2, 4" target="0, 0, 0" up="0, 1, 0"/>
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
