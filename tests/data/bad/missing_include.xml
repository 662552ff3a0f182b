<mujoco>
  <include file="nothere.xml"/>
</mujoco>
