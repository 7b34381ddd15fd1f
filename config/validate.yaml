# Limits of `validate BAG` (crimp_twin.cli.validate): per signal, the largest allowed
# max % error and RMS % error, both relative to the recorded signal's peak |value| over the
# compared window. null: not checked. Override with --max-pct SIGNAL=PCT / --rms-pct.
lead_s: 0.5   # model time simulated before the recorded trigger press [s]
thresholds:
  ram_position: {max_pct: 5.0, rms_pct: null, provenance: "paper: Table 1, position max % error 4.77 %"}
  energy: {max_pct: 8.0, rms_pct: null, provenance: "paper: Table 1, energy max % error 7.59 %"}
  cylinder_pressure: {max_pct: 3.0, rms_pct: null, provenance: "assumed: 10x the synthetic reference's 0.2 % (12-bit sensor and noise), below the 5 % of a 5 % cutoff error"}
  pump_pressure: {max_pct: null, rms_pct: null, provenance: "assumed: not checked; the pump chamber is not measurable on the real tool"}
  sensor_pressure: {max_pct: 3.0, rms_pct: null, provenance: "assumed: as cylinder_pressure"}
  motor_current: {max_pct: null, rms_pct: 5.0, provenance: "assumed: RMS only; the pump-stroke ripple through a 200 Hz clamp gives max errors of ~17 % on the synthetic reference (the paper: inrush and slope errors)"}
