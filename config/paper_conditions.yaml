# The 20 conditions of the paper's Table 3 (Section 2), four per group; each group varies
# one input from the base 2500 kg, 325 m2, 65 m/s, 3550 m, 67.5 deg. Altitudes follow the
# table's start (10 m) and increment (2300 m): 10, 2310, 4610, 6910 m. Every input not
# given here keeps its default (the validation case ratios, lambdas and n = 1).
conditions:
  - {id: 1, group: load_mass, load_mass_kg: 1000, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 2, group: load_mass, load_mass_kg: 2000, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 3, group: load_mass, load_mass_kg: 3000, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 4, group: load_mass, load_mass_kg: 4000, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 5, group: canopy_area, load_mass_kg: 2500, canopy_area_m2: 250, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 6, group: canopy_area, load_mass_kg: 2500, canopy_area_m2: 300, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 7, group: canopy_area, load_mass_kg: 2500, canopy_area_m2: 350, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 8, group: canopy_area, load_mass_kg: 2500, canopy_area_m2: 400, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 9, group: deploy_speed, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 50, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 10, group: deploy_speed, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 60, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 11, group: deploy_speed, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 70, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 12, group: deploy_speed, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 80, deploy_altitude_m: 3550, deploy_angle_deg: 67.5}
  - {id: 13, group: deploy_altitude, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 10, deploy_angle_deg: 67.5}
  - {id: 14, group: deploy_altitude, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 2310, deploy_angle_deg: 67.5}
  - {id: 15, group: deploy_altitude, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 4610, deploy_angle_deg: 67.5}
  - {id: 16, group: deploy_altitude, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 6910, deploy_angle_deg: 67.5}
  - {id: 17, group: deploy_angle, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 45}
  - {id: 18, group: deploy_angle, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 60}
  - {id: 19, group: deploy_angle, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 75}
  - {id: 20, group: deploy_angle, load_mass_kg: 2500, canopy_area_m2: 325, deploy_speed_mps: 65, deploy_altitude_m: 3550, deploy_angle_deg: 90}
