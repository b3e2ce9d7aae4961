<!-- A third-person camera: <camera type="thirdperson"> with a <group> inside it, the player.
     The camera orbits the player and follows it; in `engine run`, W A S D walk it (W forwards,
     away from the camera), Space and Shift lift and lower it, the arrows or a mouse drag turn the
     camera around it.

     The player's group is placed at the camera's lookAt, its +Z turned away from the camera,
     and then its own transform applies (as in the original engine): so the group's steps are
     relative to the player's origin.  A still render (`engine render`) shows the player where
     the window starts it. -->
<world>
    <window width="640" height="480" />
    <camera type="thirdperson">
        <position x="1.5" y="2.8" z="-7.5" />
        <lookAt x="1.5" y="0.9" z="-1.5" />
        <up x="0" y="1" z="0" />
        <projection fov="55" near="0.3" far="200" />
        <group>
            <!-- body: a cylinder from the feet (0.9 below the player's origin) to the shoulders -->
            <group>
                <transform> <translate x="0" y="-0.9" z="0" /> <scale x="0.35" y="1.2" z="0.35" /> </transform>
                <models>
                    <model file="models/cylinder_1_1_32_1.3d" name="player">
                        <color> <diffuse R="40" G="110" B="220" /> <ambient R="8" G="22" B="44" /> </color>
                    </model>
                </models>
            </group>
            <!-- head, and a nose pointing forwards (+Z) -->
            <group>
                <transform> <translate x="0" y="0.6" z="0" /> <scale x="0.3" y="0.3" z="0.3" /> </transform>
                <models>
                    <model file="models/sphere_1_32_16.3d" name="player">
                        <color> <diffuse R="240" G="200" B="160" /> <ambient R="48" G="40" B="32" /> </color>
                    </model>
                </models>
                <group>
                    <transform>
                        <translate x="0" y="0" z="0.9" />
                        <rotate angle="90" x="1" y="0" z="0" />
                        <scale x="0.25" y="0.6" z="0.25" />
                    </transform>
                    <models>
                        <model file="models/cone_1_1_32_1.3d" name="player">
                            <color> <diffuse R="230" G="70" B="50" /> <ambient R="46" G="14" B="10" /> </color>
                        </model>
                    </models>
                </group>
            </group>
        </group>
    </camera>
    <lights>
        <light type="directional" dirX="-0.4" dirY="1" dirZ="-0.5" />
    </lights>
    <group>
        <!-- the ground: 30 x 30, a square a unit -->
        <group>
            <transform> <scale x="30" y="1" z="30" /> </transform>
            <models>
                <model file="models/plane_1_1.3d" name="ground">
                    <texture file="textures/ground.png" />
                    <color> <diffuse R="205" G="205" B="205" /> <ambient R="50" G="50" B="50" /> </color>
                </model>
            </models>
        </group>
        <!-- trees (a trunk and a crown) and crates around the player -->
        <group>
            <transform> <translate x="-3" y="0" z="4" /> </transform>
            <group>
                <transform> <scale x="0.2" y="1" z="0.2" /> </transform>
                <models> <model file="models/cylinder_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="120" G="80" B="40" /> <ambient R="24" G="16" B="8" /> </color>
                </model> </models>
            </group>
            <group>
                <transform> <translate x="0" y="0.8" z="0" /> <scale x="0.9" y="2" z="0.9" /> </transform>
                <models> <model file="models/cone_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="40" G="150" B="60" /> <ambient R="8" G="30" B="12" /> </color>
                </model> </models>
            </group>
        </group>
        <group>
            <transform> <translate x="3.5" y="0" z="6" /> </transform>
            <group>
                <transform> <scale x="0.2" y="1" z="0.2" /> </transform>
                <models> <model file="models/cylinder_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="120" G="80" B="40" /> <ambient R="24" G="16" B="8" /> </color>
                </model> </models>
            </group>
            <group>
                <transform> <translate x="0" y="0.8" z="0" /> <scale x="0.9" y="2" z="0.9" /> </transform>
                <models> <model file="models/cone_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="40" G="150" B="60" /> <ambient R="8" G="30" B="12" /> </color>
                </model> </models>
            </group>
        </group>
        <group>
            <transform> <translate x="-5" y="0" z="9" /> </transform>
            <group>
                <transform> <scale x="0.2" y="1" z="0.2" /> </transform>
                <models> <model file="models/cylinder_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="120" G="80" B="40" /> <ambient R="24" G="16" B="8" /> </color>
                </model> </models>
            </group>
            <group>
                <transform> <translate x="0" y="0.8" z="0" /> <scale x="0.9" y="2" z="0.9" /> </transform>
                <models> <model file="models/cone_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="40" G="150" B="60" /> <ambient R="8" G="30" B="12" /> </color>
                </model> </models>
            </group>
        </group>
        <group>
            <transform> <translate x="1" y="0" z="11" /> </transform>
            <group>
                <transform> <scale x="0.2" y="1" z="0.2" /> </transform>
                <models> <model file="models/cylinder_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="120" G="80" B="40" /> <ambient R="24" G="16" B="8" /> </color>
                </model> </models>
            </group>
            <group>
                <transform> <translate x="0" y="0.8" z="0" /> <scale x="0.9" y="2" z="0.9" /> </transform>
                <models> <model file="models/cone_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="40" G="150" B="60" /> <ambient R="8" G="30" B="12" /> </color>
                </model> </models>
            </group>
        </group>
        <group>
            <transform> <translate x="6" y="0" z="2" /> </transform>
            <group>
                <transform> <scale x="0.2" y="1" z="0.2" /> </transform>
                <models> <model file="models/cylinder_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="120" G="80" B="40" /> <ambient R="24" G="16" B="8" /> </color>
                </model> </models>
            </group>
            <group>
                <transform> <translate x="0" y="0.8" z="0" /> <scale x="0.9" y="2" z="0.9" /> </transform>
                <models> <model file="models/cone_1_1_32_1.3d" name="tree">
                    <color> <diffuse R="40" G="150" B="60" /> <ambient R="8" G="30" B="12" /> </color>
                </model> </models>
            </group>
        </group>
        <group>
            <transform> <translate x="2" y="0.4" z="3" /> <rotate angle="20" x="0" y="1" z="0" /> <scale x="0.8" y="0.8" z="0.8" /> </transform>
            <models> <model file="models/box_1_1.3d" name="crate">
                <color> <diffuse R="190" G="140" B="70" /> <ambient R="38" G="28" B="14" /> </color>
            </model> </models>
        </group>
        <group>
            <transform> <translate x="-2.5" y="0.4" z="1.5" /> <rotate angle="-35" x="0" y="1" z="0" /> <scale x="0.8" y="0.8" z="0.8" /> </transform>
            <models> <model file="models/box_1_1.3d" name="crate">
                <color> <diffuse R="190" G="140" B="70" /> <ambient R="38" G="28" B="14" /> </color>
            </model> </models>
        </group>
        <group>
            <transform> <translate x="-1" y="0.4" z="7" /> <rotate angle="10" x="0" y="1" z="0" /> <scale x="0.8" y="0.8" z="0.8" /> </transform>
            <models> <model file="models/box_1_1.3d" name="crate">
                <color> <diffuse R="190" G="140" B="70" /> <ambient R="38" G="28" B="14" /> </color>
            </model> </models>
        </group>
    </group>
</world>
