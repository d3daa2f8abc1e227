<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="integrator" value="path"/>

    <integrator type="moment">
        <integrator type="$integrator">
            <integer name="max_depth" value="4"/>
        </integrator>
    </integrator>

    <include filename="fragments/content.xml"/>

    <!-- flip_normals on a rectangle light (its +z normal points up, away from the scene:
         flipped, it lights the scene) and on a PLY sphere (flipped, its one-sided diffuse
         surface faces inwards, so it is black from outside but still casts a shadow). -->
    <shape type="rectangle">
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world">
            <scale x="0.5" y="0.3"/>
            <rotate x="1" angle="-70"/>
            <translate value="0.2, 1.4, 0.5"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="6, 5, 4"/>
        </emitter>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.3, 0.3, 0.3"/>
        </bsdf>
    </shape>

    <shape type="ply">
        <string name="filename" value="meshes/uv_sphere.ply"/>
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world">
            <scale value="0.35"/>
            <translate value="-0.5, 0.35, 0.3"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.6, 0.3"/>
        </bsdf>
    </shape>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="1.8, 1.6, 3.6" target="0, 0.5, 0" up="0, 1, 0"/>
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
