<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- A tilted rectangle bumped by a sinusoidal height bitmap (scale and both flags off
         their defaults) over a rough plastic, and a sphere bumped by the same map with the
         defaults (shadowing function on) over a diffuse: the relief follows each shape's
         ∂p/∂u and ∂p/∂v. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="-35"/>
            <translate value="0.25, 1.2, -0.7"/>
        </transform>
        <bsdf type="bumpmap">
            <texture type="bitmap" name="arbitrary">
                <string name="filename" value="textures/bumps_height.png"/>
                <boolean name="raw" value="true"/>
            </texture>
            <float name="scale" value="0.3"/>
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
        <bsdf type="bumpmap">
            <texture type="bitmap" name="height">
                <string name="filename" value="textures/bumps_height.png"/>
                <boolean name="raw" value="true"/>
            </texture>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.2, 0.5, 0.7"/>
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
