"""The experiment of SPEC.md §6, headless: conditions from the pipeline, the laser's
positioning, the protocol, the runner and its pictures.

conditions (Expert / ITCM-high / ITCM-low from `itcm plan`) → positioning (the
base laser's placement error) → protocol (orders, repetitions, seeds) → runner
(trials in parallel, resumable, trials.csv and Table 2) → films (MP4, snapshots,
the three poses on the TS-ITCM) → ablations (one operator model part off at a time).
"""
