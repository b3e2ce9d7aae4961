<!-- Textures in the generator's two layouts for the box and the cylinder (textures/ is drawn by
     build.py).  Left to right:
       box, single texture       every face shows the whole image: a checkerboard
       box, multi-textured       the faces are the cells of a 4x3 cross in one image
                                 (generator box 1.4 1 multi-textured), here a die: opposite faces
                                 add up to 7
       cylinder, single texture  the side wraps the image once around; each cap shows it as a
                                 disc: a brick tower
       cylinder, multi-textured  the barrel layout, a side band and two lid discs in one image
                                 (generator cylinder 0.7 1.6 32 1 multi-textured): a tin can
     A texture multiplies the ambient and diffuse light; diffuse 205 plus ambient 50 keeps its
     colours where the light falls straight on. -->
<world>
    <window width="640" height="480" />
    <camera>
        <position x="0" y="3.2" z="7.4" />
        <lookAt x="0" y="0.75" z="0" />
        <up x="0" y="1" z="0" />
        <projection fov="50" near="1" far="100" />
    </camera>
    <lights>
        <light type="directional" dirX="0.35" dirY="0.8" dirZ="1" />
    </lights>
    <group>
        <group>
            <transform>
                <translate x="-3.3" y="0.7" z="0" />
                <rotate angle="-30" x="0" y="1" z="0" />
            </transform>
            <models>
                <model file="models/box_1.4_1.3d" name="checker box">
                    <texture file="textures/checker.png" />
                    <color> <diffuse R="205" G="205" B="205" /> <ambient R="50" G="50" B="50" /> </color>
                </model>
            </models>
        </group>
        <group>
            <transform>
                <translate x="-1.1" y="0.7" z="0" />
                <rotate angle="-30" x="0" y="1" z="0" />
            </transform>
            <models>
                <model file="models/box_1.4_1_multi-textured.3d" name="die">
                    <texture file="textures/die.png" />
                    <color> <diffuse R="205" G="205" B="205" /> <ambient R="50" G="50" B="50" /> </color>
                </model>
            </models>
        </group>
        <group>
            <transform> <translate x="1.1" y="0" z="0" /> </transform>
            <models>
                <model file="models/cylinder_0.7_1.6_32_1.3d" name="brick tower">
                    <texture file="textures/bricks.png" />
                    <color> <diffuse R="205" G="205" B="205" /> <ambient R="50" G="50" B="50" /> </color>
                </model>
            </models>
        </group>
        <group>
            <transform> <translate x="3.2" y="0" z="0" /> </transform>
            <models>
                <model file="models/cylinder_0.7_1.6_32_1_multi-textured.3d" name="tin can">
                    <texture file="textures/can.png" />
                    <color> <diffuse R="205" G="205" B="205" /> <ambient R="50" G="50" B="50" /> </color>
                </model>
            </models>
        </group>
    </group>
</world>
