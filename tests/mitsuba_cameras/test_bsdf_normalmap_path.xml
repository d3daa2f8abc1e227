<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- A tilted rectangle with a bitmap normal map (both flags off) over a rough plastic,
         and a sphere whose normals all have one constant tilt (the flags' defaults;
         Mitsuba's checkerboard has no eval_3) over an anisotropic rough conductor: the
         mapped normals are in each shape's ∂p/∂u frame. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="-35"/>
            <translate value="0.25, 1.2, -0.7"/>
        </transform>
        <bsdf type="normalmap">
            <texture type="bitmap" name="normalmap">
                <string name="filename" value="textures/bumps_normal.png"/>
                <boolean name="raw" value="true"/>
            </texture>
            <boolean name="flip_invalid_normals" value="false"/>
            <boolean name="use_shadowing_function" value="false"/>
            <bsdf type="roughplastic">
                <rgb name="diffuse_reflectance" value="0.6, 0.45, 0.2"/>
                <float name="alpha" value="0.2"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="-0.5" y="0.45" z="0.2"/>
        <float name="radius" value="0.45"/>
        <bsdf type="normalmap">
            <rgb name="normalmap" value="0.7, 0.38, 0.85"/>
            <bsdf type="roughconductor">
                <string name="distribution" value="ggx"/>
                <float name="alpha_u" value="0.05"/>
                <float name="alpha_v" value="0.35"/>
                <rgb name="eta" value="0.2, 0.45, 1.4"/>
                <rgb name="k" value="3.6, 2.4, 1.8"/>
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
            <integer name="width" value="48"/>
            <integer name="height" value="36"/>
            <rfilter type="box"/>
        </film>
    </sensor>
</scene>
