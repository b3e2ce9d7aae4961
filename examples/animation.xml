<!-- Animation, a pure function of time.  In the middle a turnstile makes a full turn every 4
     seconds (<rotate time="4">, 90 degrees a second).  Around it a cone flies a closed
     Catmull-Rom loop through eight points, rising and falling, once every 8 seconds
     (<translate time="8">: it passes through one point a second).  With align="true" the
     cone's +X axis follows the path; the cone, turned to point along +X, flies nose first.
     The loop itself is drawn too (key L in the window hides it). -->
<world>
    <window width="640" height="480" />
    <camera>
        <position x="0" y="6.5" z="6.5" />
        <lookAt x="0" y="0.6" z="0" />
        <up x="0" y="1" z="0" />
        <projection fov="45" near="1" far="100" />
    </camera>
    <lights>
        <light type="directional" dirX="0.3" dirY="1" dirZ="0.6" />
    </lights>
    <group>
        <!-- the turnstile: a post and two crossed bars, all turning -->
        <group>
            <transform> <rotate time="4" x="0" y="1" z="0" /> </transform>
            <group>
                <transform> <scale x="0.2" y="1.2" z="0.2" /> </transform>
                <models>
                    <model file="models/cylinder_1_1_32_1.3d" name="post">
                        <color> <diffuse R="150" G="150" B="160" /> <ambient R="30" G="30" B="32" /> </color>
                    </model>
                </models>
            </group>
            <group>
                <transform> <translate x="0" y="1" z="0" /> <scale x="2.4" y="0.15" z="0.3" /> </transform>
                <models>
                    <model file="models/box_1_1.3d" name="bar">
                        <color> <diffuse R="220" G="60" B="50" /> <ambient R="40" G="10" B="8" /> </color>
                    </model>
                </models>
            </group>
            <group>
                <transform> <translate x="0" y="1" z="0" /> <scale x="0.3" y="0.15" z="2.4" /> </transform>
                <models>
                    <model file="models/box_1_1.3d" name="cross bar">
                        <color> <diffuse R="240" G="200" B="60" /> <ambient R="40" G="34" B="10" /> </color>
                    </model>
                </models>
            </group>
        </group>
        <!-- the flyer: along the loop, +X forward -->
        <group>
            <transform>
                <translate time="8" align="true">
                    <point x="3" y="0.5" z="0" />
                    <point x="2.1" y="1.5" z="2.1" />
                    <point x="0" y="0.5" z="3" />
                    <point x="-2.1" y="1.5" z="2.1" />
                    <point x="-3" y="0.5" z="0" />
                    <point x="-2.1" y="1.5" z="-2.1" />
                    <point x="0" y="0.5" z="-3" />
                    <point x="2.1" y="1.5" z="-2.1" />
                </translate>
                <rotate angle="-90" x="0" y="0" z="1" />
                <scale x="0.35" y="1" z="0.35" />
                <translate x="0" y="-0.5" z="0" />
            </transform>
            <models>
                <model file="models/cone_1_1_32_1.3d" name="flyer">
                    <color> <diffuse R="40" G="140" B="230" /> <ambient R="8" G="28" B="46" />
                            <specular R="255" G="255" B="255" /> <shininess value="40" /> </color>
                </model>
            </models>
        </group>
    </group>
</world>
