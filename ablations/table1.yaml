# Table I of the paper (closed loop, Bench2Drive, 220 routes): our rows and the paper's values.
# Read by the report (not yet built) to put the paper's numbers beside ours.
table: closed_loop
columns: [DS, SR, Eff, CRoute, Coll_per_km, Merge, Overtake, EmgBrake, GiveWay, TSign, MA_mean]
rows:
  expert:        {label: "PDM-Lite expert",   paper: [97.02, 92.27, 250.04, 3.64, 0.347, 88.75, 93.33, 98.33, 90.00, 93.68, 92.82]}
  tfpp_single:   {label: "TF++",              paper: [84.41, 69.09, 240.76, 20.45, 2.714, 66.25, 57.78, 76.67, 50.00, 82.63, 66.67]}
  tfpp:          {label: "TF++ multi-frame",  paper: [85.65, 69.09, 246.69, 22.73, 2.757, 57.50, 64.44, 81.67, 50.00, 85.79, 67.88]}
  drif_single:   {label: "DRiF single-frame", paper: [85.21, 67.27, 243.86, 25.45, 2.861, 58.75, 55.56, 78.33, 50.00, 82.11, 64.95]}
  drif:          {label: "DRiF multi-frame",  paper: [88.78, 75.91, 252.20, 15.91, 1.955, 70.00, 68.89, 85.00, 50.00, 88.95, 72.57]}
  sanity_stop:   {label: "sanity: never moves", paper: null}
  sanity_cruise: {label: "sanity: keeps lane and speed", paper: null}
