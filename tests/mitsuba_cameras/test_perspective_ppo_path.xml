<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- perspective with principal_point_offset_x and _y, fov on fov_axis y, near_clip,
         far_clip. -->
    <sensor type="perspective">
        <float name="principal_point_offset_x" value="0.18"/>
        <float name="principal_point_offset_y" value="-0.12"/>
        <float name="fov" value="38"/>
        <string name="fov_axis" value="y"/>
        <float name="near_clip" value="0.2"/>
        <float name="far_clip" value="80"/>
        <transform name="to_world">
            <lookat origin="1.8, 1.6, 3.6" target="0, 0.3, 0" up="0, 1, 0"/>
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
