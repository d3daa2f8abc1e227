<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>


    <!-- Mitsuba's serialized meshes (meshes/shapes.serialized, by make_serialized.py): mesh 0,
         a coarse double-precision sphere without normals (smooth normals computed as Mitsuba
         computes them), checkered on its uv; mesh 1, a curved strip whose file normals are
         dropped for face normals, flipped so that its concave, lit face turns to the camera. -->
    <shape type="serialized">
        <string name="filename" value="meshes/shapes.serialized"/>
        <transform name="to_world">
            <scale value="0.4"/>
            <rotate x="1" angle="20"/>
            <translate value="-0.55, 0.45, 1.2"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.85, 0.8, 0.2"/>
                <rgb name="color1" value="0.1, 0.2, 0.7"/>
                <transform name="to_uv">
                    <scale x="2" y="2"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="serialized">
        <string name="filename" value="meshes/shapes.serialized"/>
        <integer name="shape_index" value="1"/>
        <boolean name="face_normals" value="true"/>
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world">
            <scale x="0.5" y="0.4" z="0.5"/>
            <rotate y="1" angle="200"/>
            <translate value="-0.1, 0.95, 1.3"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.7, 0.8"/>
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
