"""Recorded outputs of the model: regression values, NOT independent references.

Every number here is parafoil_sim's own output, recorded at commit 9619247 (2026-12-14) with
``simulate_drop(OpeningInputs())`` (the validation case, default 10 s glide) and with
``run_conditions`` on ``config/paper_conditions.yaml``; the printed forms are those of the
command line and of the node's deploy reply. They exist only to detect an unintended change
of the model's numbers. That the numbers are right is shown elsewhere, against sources that
share no code with the model: the oracle (test_oracle.py, which also checks the values
recorded here) and the identities, tables and closed forms (test_identities.py).

If a deliberate change of the model moves them: check it against those tests first, then
re-record the values here, in this file only, and say why in the commit message.
"""

RECORDED_AT_COMMIT = '9619247'

VALIDATION_SUMMARY = {
    'peak_force_n': 8654.996247518255,
    'peak_time_s': 0.363620856247815,
    'peak_load_factor': 4.4128199984287475,
    'peak_stage': 'initial_inflation',
    't_f1_s': 1.0925484305920792,
    't_f2_s': 1.4858658656052277,
    'velocity_at_peak_mps': 29.994867543735648,
    'altitude_loss_opening_m': 7.367963104108753,
    'path_angle_full_open_deg': 38.01758549967839,
    'final_time_s': 11.485865865605227,
    'final_speed_mps': 9.532995280208539,
    'final_path_angle_deg': 19.951117719248167,
    'final_altitude_m': 488.7836572310029,
    'landed': False,
}

#: The validation case as the tools print it (simulate_opening, opening_node's deploy reply).
VALIDATION_PRINTED = {'peak_force_n': '8655.0', 'peak_time_s': '0.364'}
DEPLOYED_MESSAGE = 'deployed: peak opening force 8655.0 N at 0.364 s; t_f1 1.093 s; t_f2 1.486 s'

#: Table 3 (config/paper_conditions.yaml): condition id -> (peak_force_n, peak_time_s).
TABLE3_PEAKS = {
    1: (70934.89946895157, 0.39670087338776877),
    2: (104662.42991609887, 0.5770148207734136),
    3: (132420.64081831076, 0.7204202507810629),
    4: (157141.0656191539, 0.8446023734686079),
    5: (112719.06058730044, 0.701194399811611),
    6: (117061.23350612473, 0.6664893682166166),
    7: (120893.90003588749, 0.6384720967229608),
    8: (124338.08052712058, 0.6151336129599438),
    9: (78497.46101188641, 0.8961182677013191),
    10: (104247.84454569197, 0.7165947623159441),
    11: (135067.9611937125, 0.5980207028915164),
    12: (170850.4759623931, 0.5139018196889676),
    13: (72369.1758743701, 0.16652521712801632),
    14: (125597.46850564441, 0.6079139384256033),
    15: (113606.10877047681, 0.6931198618908264),
    16: (102420.83860153475, 0.7972344026726274),
    17: (115976.18350310784, 0.6412411032311324),
    18: (118224.6093996038, 0.6490435072862533),
    19: (119616.38596794454, 0.6537633536059936),
    20: (120087.66240600047, 0.65534060570418),
}
