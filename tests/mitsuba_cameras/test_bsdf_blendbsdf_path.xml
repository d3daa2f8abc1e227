<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- Two blends: a diffuse and a rough gold-like conductor mixed by a checkerboard weight
         (read as a scalar: Mitsuba's eval_1 swaps the checkerboard's colours), and a smooth
         conductor (a delta lobe) mixed with a diffuse by a constant weight. -->
    <shape type="sphere">
        <point name="center" x="-0.45" y="0.45" z="0.2"/>
        <float name="radius" value="0.45"/>
        <bsdf type="blendbsdf">
            <texture type="checkerboard" name="weight">
                <float name="color0" value="0.15"/>
                <float name="color1" value="0.85"/>
                <transform name="to_uv">
                    <scale x="5" y="3"/>
                </transform>
            </texture>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.2, 0.35, 0.7"/>
            </bsdf>
            <bsdf type="roughconductor">
                <string name="distribution" value="ggx"/>
                <float name="alpha" value="0.15"/>
                <rgb name="eta" value="0.2, 0.45, 1.4"/>
                <rgb name="k" value="3.6, 2.4, 1.8"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0.55" y="0.35" z="-0.5"/>
        <float name="radius" value="0.35"/>
        <bsdf type="blendbsdf">
            <float name="weight" value="0.3"/>
            <bsdf type="conductor">
                <rgb name="eta" value="1.5, 1.1, 0.9"/>
                <rgb name="k" value="3.0, 2.8, 2.6"/>
            </bsdf>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.8, 0.3, 0.2"/>
            </bsdf>
        </bsdf>
    </shape>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="1.2, 1.4, 3.3" target="0, 0.4, 0" up="0, 1, 0"/>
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
