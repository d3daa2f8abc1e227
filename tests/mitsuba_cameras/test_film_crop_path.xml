<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- An hdrfilm crop: offsets and size off their defaults (0, 0 and the whole film). -->
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="1.8, 1.6, 3.6" target="0, 0.3, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="32"/>
            <integer name="height" value="24"/>
            <integer name="crop_offset_x" value="7"/>
            <integer name="crop_offset_y" value="5"/>
            <integer name="crop_width" value="18"/>
            <integer name="crop_height" value="13"/>
            <rfilter type="box"/>
        </film>
    </sensor>
</scene>
