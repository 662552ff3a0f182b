<mujoco>
  <worldbody>
    <body>
      <joint type="hinge"/>
      <geom size="0.1"/>
    </body>
  </worldbody>
</mujoco>
