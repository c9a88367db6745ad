"""The fire mission (thesis §3.5): the quadrotor's flight control (``quadrotor``), take-off and landing on
its carrier QGV (``uav_carrier``), the fire's spread model (``fire_spread``), fire detection in the UAVs'
images (``fire_detection``), the leader's perimeter estimate (``fire_perimeter``) and the mission's phases
(``fire_mission``)."""
