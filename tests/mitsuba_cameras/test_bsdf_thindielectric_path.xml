<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- A thin pane between the camera and the scene, tilted so that it also reflects the sky:
         int_ior, specular_reflectance and specular_transmittance off their defaults. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="0.9" y="0.6"/>
            <rotate y="1" angle="30"/>
            <rotate x="1" angle="-20"/>
            <translate value="0.6, 0.8, 1.9"/>
        </transform>
        <bsdf type="thindielectric">
            <float name="int_ior" value="1.7"/>
            <rgb name="specular_reflectance" value="0.9, 0.7, 0.5"/>
            <rgb name="specular_transmittance" value="0.5, 0.8, 0.9"/>
        </bsdf>
    </shape>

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
            <rfilter type="box"/>
        </film>
    </sensor>
</scene>
