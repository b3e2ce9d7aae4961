<!-- Picking: every model with a name="..." can be picked.  In `engine run`, click an object and
     the HUD shows its name; from Python, scene.pick(x, y, backend.read_ids()) returns it.  The
     floor has no name: clicking it picks an entity whose name is "". -->
<world>
    <window width="640" height="480" />
    <camera>
        <position x="0" y="4" z="6" />
        <lookAt x="0" y="0.4" z="0" />
        <up x="0" y="1" z="0" />
        <projection fov="50" near="1" far="100" />
    </camera>
    <lights>
        <light type="directional" dirX="0.4" dirY="1" dirZ="0.6" />
    </lights>
    <group>
        <group>
            <transform> <translate x="0" y="-0.01" z="0" /> <scale x="6" y="1" z="4" /> </transform>
            <models>
                <model file="models/plane_1_1.3d">
                    <color> <diffuse R="90" G="95" B="100" /> <ambient R="25" G="25" B="28" /> </color>
                </model>
            </models>
        </group>
        <group>
            <transform> <translate x="-2.2" y="0.5" z="-0.6" /> <rotate angle="20" x="0" y="1" z="0" /> </transform>
            <models>
                <model file="models/box_1_1.3d" name="red cube">
                    <color> <diffuse R="210" G="40" B="40" /> <ambient R="40" G="8" B="8" /> </color>
                </model>
            </models>
        </group>
        <group>
            <transform> <translate x="-0.7" y="0.6" z="0.8" /> <scale x="0.6" y="0.6" z="0.6" /> </transform>
            <models>
                <model file="models/sphere_1_32_16.3d" name="green ball">
                    <color> <diffuse R="50" G="180" B="60" /> <ambient R="10" G="36" B="12" /> </color>
                </model>
            </models>
        </group>
        <group>
            <transform> <translate x="0.8" y="0" z="-0.8" /> <scale x="0.6" y="1.6" z="0.6" /> </transform>
            <models>
                <model file="models/cone_1_1_32_1.3d" name="blue cone">
                    <color> <diffuse R="50" G="90" B="220" /> <ambient R="10" G="18" B="44" /> </color>
                </model>
            </models>
        </group>
        <group>
            <transform>
                <translate x="2.3" y="0.6" z="0.6" />
                <rotate angle="70" x="1" y="0" z="0" />
                <scale x="0.6" y="0.6" z="0.6" />
            </transform>
            <models>
                <model file="models/torus_1_0.3_48_16.3d" name="gold ring">
                    <color> <diffuse R="230" G="180" B="50" /> <ambient R="46" G="36" B="10" />
                            <specular R="255" G="240" B="200" /> <shininess value="50" /> </color>
                </model>
            </models>
        </group>
    </group>
</world>
