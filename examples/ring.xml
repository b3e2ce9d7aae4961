<!-- A plugin primitive: the ring (generator ring 1.35 2.4 96) is not built into the generator;
     plugins/ring.py declares it and pyproject.toml registers it in the cgengine.primitives
     entry-point group, the way any package can add primitives (docs/PLUGINS.md).  Here it is a
     planet's rings, tilted with the planet.  The ring is two-sided, so it is lit and drawn from
     above and below alike; its texture coordinate s runs from the inner edge (0) to the outer
     (1), so textures/gradient.png paints bands across it. -->
<world>
    <window width="640" height="480" />
    <camera>
        <position x="0" y="2.4" z="6.4" />
        <lookAt x="0" y="0" z="0" />
        <up x="0" y="1" z="0" />
        <projection fov="45" near="1" far="100" />
    </camera>
    <lights>
        <light type="directional" dirX="-0.4" dirY="1" dirZ="0.8" />
    </lights>
    <group>
        <transform>
            <rotate angle="-20" x="0" y="0" z="1" />
            <rotate angle="15" x="1" y="0" z="0" />
        </transform>
        <models>
            <model file="models/sphere_1_32_16.3d" name="planet">
                <color> <diffuse R="225" G="170" B="95" /> <ambient R="25" G="19" B="10" /> </color>
            </model>
            <model file="models/ring_1.35_2.4_96.3d" name="rings">
                <texture file="textures/gradient.png" />
                <color> <diffuse R="230" G="230" B="230" /> <ambient R="25" G="25" B="25" /> </color>
            </model>
        </models>
    </group>
</world>
