<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <!-- A spot light aimed down at a grey floor and a cube, with every parameter set: its
         linear ramp (cutoff 38°, beam 14°) and a checkerboard projected over the cone, whose
         unequal cell counts (neither whole nor half: a checkerboard of 2.5 cells is symmetric
         under a 180° turn) and a tilted `up` make a turned, mirrored or stretched projection
         show. A dim sky lights the rest. -->
    <emitter type="spot">
        <transform name="to_world">
            <lookat origin="0.6, 2.4, 1.1" target="-0.1, 0, 0.1" up="0.3, 0, -1"/>
        </transform>
        <rgb name="intensity" value="9, 7.5, 6"/>
        <float name="cutoff_angle" value="38"/>
        <float name="beam_width" value="14"/>
        <texture type="checkerboard" name="texture">
            <rgb name="color0" value="1, 0.9, 0.3"/>
            <rgb name="color1" value="0.15, 0.35, 1"/>
            <transform name="to_uv">
                <scale x="2.3" y="1.7"/>
            </transform>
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
