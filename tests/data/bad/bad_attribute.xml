<mujoco>
  <worldbody>
    <body>
      <joint type="hinge" damping="abc"/>
      <geom size="0.1"/>
    </body>
  </worldbody>
</mujoco>
