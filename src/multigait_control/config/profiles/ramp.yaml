# The demo's forward-speed sweep: from standing up through every range of Table 5 (walk, trot,
# gallop 2.4 Hz, gallop 3.2 Hz) to the top of the gaits' feasible ranges, and back down to
# standing, slowly enough that every switch is followed by two seconds in its gait (the
# joint-velocity ratio of section 4.2.4 needs them), in a minute of sim time.
# Segments: hold {speed, duration} or ramp {from, to, duration}; speeds m/s, durations s of sim time.
rate: 20          # /cmd_vel publish rate (Hz of sim time)
segments:
  - hold: {speed: 0.0, duration: 2.0}
  - ramp: {from: 0.0, to: 0.3, duration: 3.0}
  - hold: {speed: 0.3, duration: 3.0}
  - ramp: {from: 0.3, to: 0.6, duration: 3.0}
  - hold: {speed: 0.6, duration: 3.0}
  - ramp: {from: 0.6, to: 1.2, duration: 4.0}
  - hold: {speed: 1.2, duration: 3.0}
  - ramp: {from: 1.2, to: 2.3, duration: 6.0}
  - hold: {speed: 2.3, duration: 4.0}
  - ramp: {from: 2.3, to: 1.2, duration: 6.0}
  - hold: {speed: 1.2, duration: 3.0}
  - ramp: {from: 1.2, to: 0.6, duration: 4.0}
  - hold: {speed: 0.6, duration: 3.0}
  - ramp: {from: 0.6, to: 0.0, duration: 5.0}
  - hold: {speed: 0.0, duration: 4.0}
