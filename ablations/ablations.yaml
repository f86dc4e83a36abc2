# The four ablation tables of the paper (DS, SR, MA-Mean), all from 4-frame inputs and one stage-1 checkpoint.
columns: [DS, SR, MA_mean]
tables:
  static_risk:
    caption: "Static map and dynamic risk ablations"
    rows:
      wo_static: {label: "w/o Static", paper: [83.23, 60.00, 63.97]}
      wo_risk:   {label: "w/o Risk",   paper: [62.40, 45.45, 35.03]}
      drif:      {label: "DRiF",       paper: [88.78, 75.91, 72.57]}
  risk_sources:
    caption: "Risk sources ablations"
    rows:
      r3:    {label: "R3 (Occupancy)", paper: [86.29, 70.45, 65.90]}
      r1_r2: {label: "R1 + R2",        paper: [87.77, 72.73, 69.28]}
      drif:  {label: "R1 + R2 + R3",   paper: [88.78, 75.91, 72.57]}
  supervision:
    caption: "Absolute value supervision ablation"
    rows:
      absolute: {label: "Absolute", paper: [85.41, 70.45, 65.38]}
      drif:     {label: "Relative", paper: [88.78, 75.91, 72.57]}
  stage2_aux:
    caption: "Auxiliary task ablation"
    rows:
      stage2_aux: {label: "w/ Stage-2 Aux",  paper: [88.88, 74.55, 70.02]}
      drif:       {label: "w/o Stage-2 Aux", paper: [88.78, 75.91, 72.57]}
