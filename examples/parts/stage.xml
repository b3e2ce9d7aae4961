<!-- The stage that light_point.xml, light_directional.xml and light_spot.xml light: a floor and
     three balls of different materials.  They include it with <group file="parts/stage.xml"/>
     and add their camera and one light each: an included file contributes its groups only, so
     this one has none of those.  Its paths are relative to this folder.

     Materials (XML colours 0-255; a pixel is ambient + emissive + diffuse * N.L + specular):
       floor    pale diffuse, no ambient: black wherever no light reaches it
       matte    red diffuse, a little ambient, no specular
       shiny    blue diffuse with a white specular highlight (shininess 64)
       glowing  dark diffuse with a green emissive colour: lit or not, it glows -->
<world>
    <group>
        <group>
            <transform> <scale x="6" y="1" z="4" /> </transform>
            <models>
                <model file="../models/plane_1_1.3d" name="floor">
                    <color>
                        <diffuse R="230" G="220" B="190" />
                        <ambient R="0" G="0" B="0" />
                    </color>
                </model>
            </models>
        </group>
        <group>
            <transform> <translate x="-1.8" y="0.6" z="0" /> <scale x="0.6" y="0.6" z="0.6" /> </transform>
            <models>
                <model file="../models/sphere_1_32_16.3d" name="matte">
                    <color>
                        <diffuse R="210" G="45" B="40" />
                        <ambient R="30" G="6" B="6" />
                        <specular R="0" G="0" B="0" />
                        <shininess value="0" />
                    </color>
                </model>
            </models>
        </group>
        <group>
            <transform> <translate x="0" y="0.6" z="0" /> <scale x="0.6" y="0.6" z="0.6" /> </transform>
            <models>
                <model file="../models/sphere_1_32_16.3d" name="shiny">
                    <color>
                        <diffuse R="30" G="70" B="200" />
                        <ambient R="4" G="10" B="30" />
                        <specular R="255" G="255" B="255" />
                        <shininess value="64" />
                    </color>
                </model>
            </models>
        </group>
        <group>
            <transform> <translate x="1.8" y="0.6" z="0" /> <scale x="0.6" y="0.6" z="0.6" /> </transform>
            <models>
                <model file="../models/sphere_1_32_16.3d" name="glowing">
                    <color>
                        <diffuse R="60" G="60" B="60" />
                        <ambient R="0" G="0" B="0" />
                        <emissive R="30" G="150" B="50" />
                    </color>
                </model>
            </models>
        </group>
    </group>
</world>
