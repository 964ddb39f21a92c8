leg:
  theta3_rad: 100
