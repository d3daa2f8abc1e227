<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- A PLY icosphere (meshes/attributes.ply, from make_attributes_ply.py) whose material
         reads its vertex and face attributes, each with a scale off the default: a blend
         weighted by the face scalar `face_w` of a diffuse coloured by the uchar vertex colour
         `vertex_color` (kept 0..255 by Mitsuba, hence the scale) and a rough conductor whose
         alpha is the interpolated vertex scalar `vertex_w` and whose tint is the face colour
         `face_color`. -->
    <shape type="ply">
        <string name="filename" value="meshes/attributes.ply"/>
        <transform name="to_world">
            <rotate x="1" angle="35"/>
            <rotate y="1" angle="20"/>
            <scale value="0.5"/>
            <translate value="-0.15, 0.5, 0.15"/>
        </transform>
        <bsdf type="blendbsdf">
            <texture type="mesh_attribute" name="weight">
                <string name="name" value="face_w"/>
                <float name="scale" value="0.8"/>
            </texture>
            <bsdf type="diffuse">
                <texture type="mesh_attribute" name="reflectance">
                    <string name="name" value="vertex_color"/>
                    <float name="scale" value="0.0035"/>
                </texture>
            </bsdf>
            <bsdf type="roughconductor">
                <string name="distribution" value="ggx"/>
                <texture type="mesh_attribute" name="alpha">
                    <string name="name" value="vertex_w"/>
                    <float name="scale" value="0.5"/>
                </texture>
                <texture type="mesh_attribute" name="specular_reflectance">
                    <string name="name" value="face_color"/>
                    <float name="scale" value="0.9"/>
                </texture>
                <rgb name="eta" value="0.2, 0.45, 1.4"/>
                <rgb name="k" value="3.6, 2.4, 1.8"/>
            </bsdf>
        </bsdf>
    </shape>

    <sensor type="perspective">
        <float name="fov" value="36"/>
        <transform name="to_world">
            <lookat origin="-0.5, 1.3, 2.3" target="-0.1, 0.45, 0.1" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="40"/>
            <integer name="height" value="30"/>
            <rfilter type="box"/>
        </film>
    </sensor>
</scene>
