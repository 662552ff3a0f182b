<mujoco>
  <worldbody>
    <body>
      <joint type="hinge" damping="nan"/>
      <geom size="0.1"/>
    </body>
  </worldbody>
</mujoco>
