# Which CPU type made each batch of seeds: ../sweep_narrow_heads/runs/ (0-2; ../runs/ until 2026-12-25) and runs/ here (3 and up), and the runs of
# ../comfort/ made from their checkpoints. Read by compare.py here and ../comfort/compare.py
# (drif.report.seed_batches): each batch is read alone, each type's batches also together, and all
# seeds together. A CPU type can train other weights than another (../cpu_type/), and a seed's
# rows are made on one machine, so every paired difference is within one type.
- cpu: AMD EPYC, family 25 model 17 (AVX-512; drif caps oneDNN at AVX2), the sweep's
  batches: [[0, 1, 2], [3, 4, 5]]
- cpu: Intel Xeon, family 6 model 207 (AVX-512)
  batches: [[6, 7, 8]]
- cpu: AMD EPYC, family 26 model 2 (AVX-512; drif caps oneDNN at AVX2), which retrains the first type's checkpoints byte for byte (../cpu_type/, block narrow)
  batches: [[9, 10, 11]]
