"""What the report says about each method: the paper's reported times and one or two sentences
per method (and how it treats torque limits), by method name. Add a method's entry here when
adding the method."""

#: the task of the paper's experiments (sec. 6.2)
PAPER_TASK = "table4"

#: motion times the paper reports, s, by method name: Table 4, and Table 3's last path-point
#: time for its published solution (the literal reading of the paper's method is the method
#: the paper ran, so it carries Table 4's 3.7341 s too)
PAPER_TIMES = {
    "bspline-ga": 3.7341,
    "bspline-ga-paper": 3.7341,
    "bspline-uniform": 3.9238,
    "bspline-random": 5.3460,
    "poly3": 3.9485,
    "poly5": 3.7954,
    "paper-table3": 3.73,
}

#: what kind of result each method gives, one or two sentences, by method name
METHOD_DESCRIPTIONS = {
    "bspline-ga": (
        "The paper's genetic algorithm over the 7-segment parametric cubic uniform B-spline, with the "
        "control points clamped so the motion starts and ends at rest; stochastic, one run per seed."),
    "bspline-ga-paper": (
        "The paper's method as literally written (path points interpolated with its eq. 9): that "
        "interpolation cannot give zero velocity and zero acceleration at both ends, so the judge "
        "is expected to find a jump from rest."),
    "bspline-uniform": (
        "Table 4, experiment 2: path points at uniformly spaced ratios along the joint line; the GA "
        "searches only the segment times."),
    "bspline-random": (
        "Table 4, experiment 3: path points at random ratios drawn from the seed; the GA searches "
        "only the segment times."),
    "poly3": (
        "Table 4, experiment 4: one cubic polynomial per joint from rest to rest, slowed until the "
        "limits hold; its acceleration jumps at t = 0 and T, an unbounded jerk, so no duration makes "
        "it jerk-feasible."),
    "poly5": (
        "Table 4, experiment 5: one quintic polynomial per joint from rest to rest (zero velocity "
        "and acceleration at both ends), the shortest duration that meets all three limits."),
    "paper-table3": (
        "The paper's own published solution (Table 3: path points and times, given to 2 decimals) "
        "rebuilt with the eq. 9 interpolation and rescored by the judge."),
    "bspline-nlp": (
        "CasADi (SQP with qpOASES, or IPOPT) over the same B-spline parameters as bspline-ga: a local "
        "optimum of the GA's own parametrization from its start (with starts > 1 the best of the uniform start "
        "and random ones drawn from the seed); with more segments it approaches the certified bound. Around "
        "obstacles its control points are free joint offsets and a collision block keeps its path clear at "
        "sample points (init \"ompl\": from ompl-nlp's solution of the same seed)."),
    "bspline-cmaes": (
        "CMA-ES (the cmaes package, restarts with a doubled population) over exactly bspline-ga's genes, box "
        "and fitness, with its 10,000 evaluations: the same family and budget searched by another optimiser."),
    "bspline-de": (
        "Differential evolution (SciPy, DE/rand/1/bin, vectorised) over exactly bspline-ga's genes, box and "
        "fitness, with its 10,000 evaluations."),
    "toppra": (
        "TOPP-RA: the velocity/acceleration-only time optimum on a fixed path (the straight joint "
        "line by default). It ignores the jerk limit, so the judge rejects it; it is a bound of a "
        "different kind, not a contender."),
    "ruckig": (
        "Ruckig: the exact jerk-limited time-optimal profile of every joint, synchronised so that all "
        "joints finish together (synchronization \"time\", the default, leaves the straight joint line; "
        "\"phase\" keeps to it); its duration is normally the slowest joint's optimum, i.e. the "
        "certified bound."),
    "drake-kto": (
        "Drake's KinematicTrajectoryOptimization: a B-spline path and its duration optimised "
        "together under velocity, acceleration and jerk bounds; it searches the path freely, not "
        "only the straight line (around obstacles with Drake's minimum-distance constraint, from the "
        "straight line or, init \"ompl\", from ompl-nlp's solution)."),
    "ompl-nlp": (
        "The MoveIt-style pipeline, path first and time second: OMPL's RRT-Connect and shortcutting, a "
        "collision-free B-spline through that path, and the jerk-limited time-optimal law along it (the NLP "
        "over the time control points only)."),
    "ompl-toppra": (
        "The same OMPL path and B-spline timed by TOPP-RA (velocity and acceleration only): the judge rejects "
        "it for jerk; it is the velocity/acceleration reference of the decoupled pipeline."),
}

#: how each method treats torque limits, added to its description where a task has them
TORQUE_NOTES = {
    "bspline-ga": "Under torque limits every individual's time law is scaled onto them too (gravity does not "
                  "scale with time: closed form per sample, tau(c) = g + (tau - g) / c^2).",
    "bspline-uniform": "Under torque limits its time scaling includes them, as bspline-ga's.",
    "bspline-random": "Under torque limits its time scaling includes them, as bspline-ga's.",
    "bspline-cmaes": "Under torque limits its time scaling includes them: it is bspline-ga's fitness.",
    "bspline-de": "Under torque limits its time scaling includes them: it is bspline-ga's fitness.",
    "bspline-ga-paper": "It ignores torque limits (no time scaling): its penalty has no torque term.",
    "bspline-nlp": "Under torque limits the torques (CasADi RNEA, payload included) are constrained at its "
                   "collocation points; with per_joint = true it searches the path too.",
    "toppra": "Under torque limits it times its path with them too (toppra's JointTorqueConstraint on the same "
              "inverse dynamics): the velocity/acceleration/torque optimum on the straight line.",
    "ruckig": "It knows no torques; with torque = \"scale\" its optimum is slowed uniformly by the smallest "
              "factor that fits the torque limits (what a practitioner does today).",
    "drake-kto": "Under torque limits Drake's AddEffortBoundsAtNormalizedTimes bounds the torques (payload in "
                 "Drake's plant) at effort_samples (default 50) uniform normalised times; between them the judge "
                 "may find more.",
    "poly3": "It ignores torque limits; the judge reports any violation.",
    "poly5": "It ignores torque limits; the judge reports any violation.",
    "paper-table3": "It ignores torque limits; the judge reports any violation.",
}
