<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- A PLY mesh without normals (the coarse UV sphere of test_shape_ply_path, its
         normals stripped) and face_normals off, as by default: Mitsuba computes angle-weighted
         vertex normals (its poles' degenerate faces leave two vertices with (1, 0, 0)), so the
         sphere is smooth-shaded; facets would show. -->
    <shape type="ply">
        <string name="filename" value="meshes/uv_sphere_nonormals.ply"/>
        <boolean name="flip_tex_coords" value="true"/>
        <transform name="to_world">
            <scale value="0.45"/>
            <rotate y="1" angle="20"/>
            <translate value="-0.2, 0.45, 0.1"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.85, 0.8, 0.2"/>
                <rgb name="color1" value="0.1, 0.2, 0.7"/>
                <transform name="to_uv">
                    <scale x="4" y="3"/>
                    <translate x="0.1" y="0.3"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <sensor type="perspective">
        <float name="fov" value="34"/>
        <transform name="to_world">
            <lookat origin="1.6, 1.3, 3.2" target="-0.1, 0.4, 0" up="0, 1, 0"/>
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
