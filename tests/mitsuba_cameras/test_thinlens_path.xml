<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- Every thinlens parameter off its default: aperture_radius, focus_distance (on the
         red cube), focal_length, near_clip, far_clip. -->
    <sensor type="thinlens">
        <float name="aperture_radius" value="0.12"/>
        <float name="focus_distance" value="3.2"/>
        <string name="focal_length" value="30mm"/>
        <float name="near_clip" value="0.3"/>
        <float name="far_clip" value="60"/>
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
