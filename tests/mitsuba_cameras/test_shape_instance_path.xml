<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- A shapegroup of two shapes, each with its own to_world and BSDF (a checkered cube, so
         that its uv shows, and a tilted plate with flip_normals), placed by three instances:
         one by reference and translated, one rotated, one scaled non-uniformly. -->
    <shape type="shapegroup" id="group">
        <shape type="obj">
            <string name="filename" value="meshes/cube.obj"/>
            <transform name="to_world">
                <scale value="0.18"/>
                <rotate y="1" angle="15"/>
                <translate value="0, 0.18, 0"/>
            </transform>
            <bsdf type="diffuse">
                <texture type="checkerboard" name="reflectance">
                    <rgb name="color0" value="0.9, 0.75, 0.2"/>
                    <rgb name="color1" value="0.15, 0.2, 0.6"/>
                    <transform name="to_uv">
                        <scale x="3" y="2"/>
                    </transform>
                </texture>
            </bsdf>
        </shape>
        <shape type="obj">
            <string name="filename" value="meshes/quad.obj"/>
            <boolean name="flip_normals" value="true"/>
            <transform name="to_world">
                <scale x="0.2" y="1" z="0.12"/>
                <rotate x="1" angle="70"/>
                <translate value="0.3, 0.25, 0.1"/>
            </transform>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.2, 0.7, 0.3"/>
            </bsdf>
        </shape>
    </shape>

    <shape type="instance">
        <ref id="group"/>
        <transform name="to_world">
            <translate value="-0.7, 0, 0.6"/>
        </transform>
    </shape>
    <shape type="instance">
        <ref id="group"/>
        <transform name="to_world">
            <rotate y="1" angle="-50"/>
            <translate value="0.2, 0, 0.9"/>
        </transform>
    </shape>
    <shape type="instance">
        <ref id="group"/>
        <transform name="to_world">
            <scale x="1.6" y="0.7" z="1.2"/>
            <translate value="-0.2, 0, -0.2"/>
        </transform>
    </shape>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0.9, 1.6, 3.4" target="-0.1, 0.2, 0.2" up="0, 1, 0"/>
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
