# Baseline gains (agent_service evaluate --gains): every law's keys.
pd: {kp: [1.0, 2.8, 0.375], kd: [0.06, 0.225, 0.03]}
pid: {kp: [1.0, 2.8, 0.375], kd: [0.06, 0.225, 0.03], ki: [0.5, 1.0, 0.2], integral_limit: [0.5, 0.5, 0.5]}
ctc: {kp: [625, 625, 625], kd: [50, 50, 50]}
ctc_dob: {kp: [625, 625, 625], kd: [50, 50, 50], filter_time_constant: 0.02}
