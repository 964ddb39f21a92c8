hydro:
  yaw_inertia_kgm2: 0
