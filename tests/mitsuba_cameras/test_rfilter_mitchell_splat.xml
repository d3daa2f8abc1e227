<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- The mitchell pixel filter with its parameters off their defaults; the checkered ground's
         edges show the filter's footprint (and, for negative lobes, its ringing). -->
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
            <rfilter type="mitchell">
                <float name="B" value="0.2"/><float name="C" value="0.5"/>
            </rfilter>
        </film>
    </sensor>
</scene>
