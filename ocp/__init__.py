"""ocp: attach physiological effects to motion-captured data.

A rebuild of Komura & Shinagawa's musculoskeletal motion conversion on modern
optimal control (CasADi + IPOPT).
"""
__version__ = "0.1.0"
