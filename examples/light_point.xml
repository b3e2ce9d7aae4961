<!-- A point light above the front left, between the matte and the shiny ball: light spreads from one place, so the floor is brightest under it and darkens away from it, and each ball is lit on the side facing it.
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
        <light type="point" posX="-0.9" posY="2" posZ="1.2" />
    </lights>
    <group file="parts/stage.xml" />
</world>
