<scene version="3.0.0">
    <!-- Shared by the camera scenes: a checkered ground, two cubes at different depths, a
         directional light and a constant sky (seen where far_clip cuts the ground). -->
    <emitter type="directional">
        <vector name="direction" value="-0.4, -1, -0.3"/>
        <rgb name="irradiance" value="2.5, 2.4, 2.2"/>
    </emitter>
    <emitter type="constant">
        <rgb name="radiance" value="0.3, 0.35, 0.45"/>
    </emitter>

    <shape type="obj">
        <string name="filename" value="meshes/quad.obj"/>
        <transform name="to_world">
            <scale value="4"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.8, 0.75"/>
                <rgb name="color1" value="0.1, 0.1, 0.12"/>
                <transform name="to_uv">
                    <scale value="8"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="obj">
        <string name="filename" value="meshes/cube.obj"/>
        <transform name="to_world">
            <scale value="0.4"/>
            <rotate y="1" angle="30"/>
            <translate value="0.6, 0.4, 0.8"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.15, 0.1"/>
        </bsdf>
    </shape>

    <shape type="obj">
        <string name="filename" value="meshes/cube.obj"/>
        <transform name="to_world">
            <scale value="0.5"/>
            <translate value="-1.0, 0.5, -1.5"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.1, 0.6, 0.2"/>
        </bsdf>
    </shape>
</scene>
