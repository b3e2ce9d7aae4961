<!-- A transform hierarchy: a robot arm whose every joint is a nested <group>.  A group's
     transform applies to everything inside it, in the order written (translate, then rotate,
     then scale, each in the frame left by the previous one).  Each limb's mesh sits in a group of
     its own that only sizes it (a unit box scaled to the limb), so that scale is not passed on to
     the next joint; the wrist's scale, on the other hand, shrinks the whole hand. -->
<world>
    <window width="640" height="480" />
    <camera>
        <position x="4.2" y="3.6" z="6" />
        <lookAt x="1.1" y="1.6" z="0" />
        <up x="0" y="1" z="0" />
        <projection fov="50" near="0.5" far="100" />
    </camera>
    <lights>
        <light type="directional" dirX="0.4" dirY="1" dirZ="0.7" />
    </lights>
    <group>
        <!-- the floor, 8 x 8, just under the axes so that they show on it -->
        <group>
            <transform> <translate x="0" y="-0.01" z="0" /> <scale x="8" y="1" z="8" /> </transform>
            <models>
                <model file="models/plane_1_1.3d" name="floor">
                    <color> <diffuse R="120" G="125" B="130" /> <ambient R="30" G="30" B="32" /> </color>
                </model>
            </models>
        </group>
        <!-- the base: a flat cylinder, radius 1, 0.4 high -->
        <group>
            <transform> <scale x="1" y="0.4" z="1" /> </transform>
            <models>
                <model file="models/cylinder_1_1_32_1.3d" name="base">
                    <color> <diffuse R="70" G="70" B="80" /> <ambient R="20" G="20" B="24" /> </color>
                </model>
            </models>
        </group>
        <!-- the shoulder: on top of the base, the whole arm turned 30 degrees about Y -->
        <group>
            <transform>
                <translate x="0" y="0.4" z="0" />
                <rotate angle="30" x="0" y="1" z="0" />
                <rotate angle="-25" x="0" y="0" z="1" />
            </transform>
            <group>
                <transform> <translate x="0" y="1" z="0" /> <scale x="0.35" y="2" z="0.35" /> </transform>
                <models>
                    <model file="models/box_1_1.3d" name="upper arm">
                        <color> <diffuse R="230" G="140" B="30" /> <ambient R="40" G="25" B="5" /> </color>
                    </model>
                </models>
            </group>
            <!-- the elbow: at the end of the 2-long upper arm, bent 80 degrees -->
            <group>
                <transform>
                    <translate x="0" y="2" z="0" />
                    <rotate angle="-80" x="0" y="0" z="1" />
                </transform>
                <group>
                    <transform> <scale x="0.3" y="0.3" z="0.3" /> </transform>
                    <models>
                        <model file="models/sphere_1_32_16.3d" name="elbow">
                            <color> <diffuse R="70" G="70" B="80" /> <ambient R="20" G="20" B="24" /> </color>
                        </model>
                    </models>
                </group>
                <group>
                    <transform> <translate x="0" y="0.8" z="0" /> <scale x="0.28" y="1.6" z="0.28" /> </transform>
                    <models>
                        <model file="models/box_1_1.3d" name="forearm">
                            <color> <diffuse R="230" G="140" B="30" /> <ambient R="40" G="25" B="5" /> </color>
                        </model>
                    </models>
                </group>
                <!-- the wrist: at the end of the 1.6-long forearm; its scale shrinks the hand -->
                <group>
                    <transform>
                        <translate x="0" y="1.6" z="0" />
                        <rotate angle="45" x="0" y="1" z="0" />
                        <scale x="0.5" y="0.5" z="0.5" />
                    </transform>
                    <group>
                        <transform> <scale x="0.45" y="0.45" z="0.45" /> </transform>
                        <models>
                            <model file="models/sphere_1_32_16.3d" name="wrist">
                                <color> <diffuse R="70" G="70" B="80" /> <ambient R="20" G="20" B="24" /> </color>
                            </model>
                        </models>
                    </group>
                    <!-- two fingers, each a unit box: 0.5 wide after the wrist's scale -->
                    <group>
                        <transform> <translate x="0.6" y="1" z="0" /> <scale x="0.3" y="1.6" z="0.5" /> </transform>
                        <models>
                            <model file="models/box_1_1.3d" name="finger">
                                <color> <diffuse R="40" G="120" B="210" /> <ambient R="8" G="24" B="42" /> </color>
                            </model>
                        </models>
                    </group>
                    <group>
                        <transform> <translate x="-0.6" y="1" z="0" /> <scale x="0.3" y="1.6" z="0.5" /> </transform>
                        <models>
                            <model file="models/box_1_1.3d" name="finger">
                                <color> <diffuse R="40" G="120" B="210" /> <ambient R="8" G="24" B="42" /> </color>
                            </model>
                        </models>
                    </group>
                </group>
            </group>
        </group>
    </group>
</world>
