# Let the converted motion take up to twice the captured time (a weak body
# may need longer), and track the capture less tightly.
transcription: {duration_bounds: [0.8, 2.0]}
weights: {tracking: 0.3, duration: 0.1}
