<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>


    <!-- A disk light (an area emitter on Mitsuba's disk, without a BSDF: black, as Mitsuba
         makes it), above the scene and tilted so that the camera sees its emitting face. -->
    <shape type="disk">
        <transform name="to_world">
            <scale value="0.3"/>
            <rotate x="1" angle="60"/>
            <translate value="-0.7, 1.0, 0.4"/>
        </transform>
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
