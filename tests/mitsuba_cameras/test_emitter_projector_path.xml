<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <!-- A projector casting a 12 × 6 slide (a gradient with an L-shaped mark near its top-left
         corner, so a turned, mirrored or stretched image shows) onto a floor and a cube, with
         every parameter set: the field of view along y of the 2:1 image, a scale, and a tilted
         up. A dim sky lights the rest. -->
    <emitter type="projector">
        <transform name="to_world">
            <lookat origin="0.5, 2.3, 1.5" target="-0.1, 0, -0.1" up="0.4, 0, -1"/>
        </transform>
        <float name="fov" value="30"/>
        <string name="fov_axis" value="y"/>
        <float name="scale" value="0.8"/>
        <texture type="bitmap" name="irradiance">
            <string name="filename" value="textures/slide.exr"/>
        </texture>
    </emitter>
    <emitter type="constant">
        <rgb name="radiance" value="0.05, 0.06, 0.08"/>
    </emitter>

    <shape type="obj">
        <string name="filename" value="meshes/quad.obj"/>
        <transform name="to_world">
            <scale value="4"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.7"/>
        </bsdf>
    </shape>

    <shape type="obj">
        <string name="filename" value="meshes/cube.obj"/>
        <transform name="to_world">
            <scale value="0.3"/>
            <rotate y="1" angle="20"/>
            <translate value="0.4, 0.3, -0.3"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.25, 0.15"/>
        </bsdf>
    </shape>

    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world">
            <lookat origin="0.3, 2.6, 3.4" target="0, 0, 0" up="0, 1, 0"/>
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
