# The robotic fish (Sec. 4.3, Eq. 27): f_B(x, t) = (c1 x + c2 x^2) sin(omega t + k x),
# k = 2 pi / wavelength, omega = 2 pi f. The paper gives no values; these are a small
# (0.3 m) carangiform robot fish. Model: hcnm_lab_fish/fish.py.
name: fish
radius: 0.05            # m, half the body width; the body is a chain of circles this size
body_length: 0.3        # m, snout to tail tip: every body circle counts for collisions
speed: 0.1              # m/s, mean over a tail beat (~1/3 body length per second)
v_max: 0.15             # m/s, kept for reference as for the disk
turn_rate_deg_s: 90.0   # in-place turn (C-start), slower than the disk's 180 deg/s
d_s: 0.05               # m, minimum dangerous distance, for every body circle: the model's 0.1 m is 1/5
                        # of the 0.5 m disk; scaled to a 0.1 m wide fish in a 3 m pond
c1: 0.05                # envelope, linear coefficient
c2: 0.2                 # 1/m, envelope, quadratic: tail-tip amplitude c1 L + c2 L^2 = 0.033 m (0.11 L)
wavelength: 0.4         # m, lambda_w: about 1.3 body lengths (carangiform)
f: 1.0                  # Hz, tail-beat frequency; at most 1 / (4 sim.dt)
