<!-- A spot light (a cone of light, 18 degrees from its axis to its edge) over the shiny ball: a bright disc on the floor with a hard edge and black outside it (the floor has no ambient).  The matte ball, outside the cone, keeps only its ambient colour; the glowing one its emissive.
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
        <light type="spot" posX="0" posY="4" posZ="0.5" dirX="0" dirY="-4" dirZ="-0.5" cutoff="18" />
    </lights>
    <group file="parts/stage.xml" />
</world>
