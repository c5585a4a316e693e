# Speed steps, one inside each Table 5 range.
rate: 20
segments:
  - hold: {speed: 0.2, duration: 4.0}
  - hold: {speed: 0.6, duration: 4.0}
  - hold: {speed: 1.4, duration: 4.0}
  - hold: {speed: 2.4, duration: 4.0}
  - hold: {speed: 0.0, duration: 2.0}
