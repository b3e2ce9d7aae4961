<!-- A directional light, like the sun, from the upper left (dirX, dirY, dirZ point towards the light): every point of the flat floor gets the same light, and every ball is lit on its upper left.
     The floor and the balls are parts/stage.xml, included. -->
<world>
    <window width="640" height="480" />
    <camera>
        <position x="0" y="3.4" z="5.8" />
        <lookAt x="0" y="0.2" z="0.5" />
        <up x="0" y="1" z="0" />
        <projection fov="50" near="1" far="100" />
    </camera>
    <lights>
        <light type="directional" dirX="-0.6" dirY="1" dirZ="0.5" />
    </lights>
    <group file="parts/stage.xml" />
</world>
