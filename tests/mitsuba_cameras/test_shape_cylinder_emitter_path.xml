<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>


    <!-- A tube light (an area emitter on Mitsuba's open cylinder, emitting outwards, without
         a BSDF: black), above the scene, with a white disk below it to catch its light. -->
    <shape type="cylinder">
        <float name="radius" value="0.06"/>
        <point name="p0" x="-0.9" y="1.1" z="-0.2"/>
        <point name="p1" x="0.7" y="1.2" z="0.1"/>
        <emitter type="area">
            <rgb name="radiance" value="12, 10, 8"/>
        </emitter>
    </shape>

    <shape type="disk">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="-90"/>
            <translate value="-0.2, 0.02, 0.6"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.9, 0.9, 0.9"/>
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
