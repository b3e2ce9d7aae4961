<!-- The six phase-1 primitives, as the generator writes them.  No <lights>, so the engine draws
     them as the assignment's unlit white wireframe.  Back row: plane, box, sphere; front row:
     cone, cylinder, torus.  The cone and the cylinder stand on y = 0 as generated; the others
     are centred at the origin and lifted onto the ground here. -->
<world>
    <window width="640" height="480" />
    <camera>
        <position x="0" y="7" z="8" />
        <lookAt x="0" y="0.2" z="0.2" />
        <up x="0" y="1" z="0" />
        <projection fov="45" near="1" far="100" />
    </camera>
    <group>
        <group>
            <transform> <translate x="-3" y="0" z="-2" /> </transform>
            <models> <model file="models/plane_2_4.3d" /> </models>           <!-- generator plane 2 4 -->
        </group>
        <group>
            <transform> <translate x="0" y="0.7" z="-2" /> </transform>
            <models> <model file="models/box_1.4_3.3d" /> </models>           <!-- generator box 1.4 3 -->
        </group>
        <group>
            <transform> <translate x="3" y="0.8" z="-2" /> </transform>
            <models> <model file="models/sphere_0.8_16_8.3d" /> </models>     <!-- generator sphere 0.8 16 8 -->
        </group>
        <group>
            <transform> <translate x="-3" y="0" z="2" /> </transform>
            <models> <model file="models/cone_0.8_1.6_16_4.3d" /> </models>   <!-- generator cone 0.8 1.6 16 4 -->
        </group>
        <group>
            <transform> <translate x="0" y="0" z="2" /> </transform>
            <models> <model file="models/cylinder_0.7_1.6_16_3.3d" /> </models> <!-- generator cylinder 0.7 1.6 16 3 -->
        </group>
        <group>
            <transform>
                <translate x="3" y="0.85" z="2" />
                <rotate angle="60" x="1" y="0" z="0" />
            </transform>
            <models> <model file="models/torus_0.6_0.25_24_10.3d" /> </models> <!-- generator torus 0.6 0.25 24 10 -->
        </group>
    </group>
</world>
