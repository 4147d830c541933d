# A finer transcription: knots every 40 ms, 3 Gauss points per span.
transcription: {knot_spacing_s: 0.04, points_per_span: 3}
