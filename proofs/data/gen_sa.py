"""The example's spectrum access game (examples/spectrum_access.toml) scaled to N players, for
the comparison with the corrected Theorem 1 in proofs/certify.md §9 and §11.

    python3 gen_sa.py N ALPHA BETA SIGMA CHECK_PERIOD HORIZON > file.toml

The example's per-player m, q, snr_db and x0 repeated every 5 players, its r, ber_target, tau,
box [0, 16], eta, kappa, c, a and delta0; its digraph repeated every 5 players (chords
2 -> 1, 4 -> 2, 5 -> 3 inside each group of five) on the directed ring through all N. sa20.toml
is `gen_sa.py 20 0.0001 9900 3.8e-5 4e-7 0.004`: the values `nse-check bounds` suggests for
the example's α = 0.14, β = 1.5, σ_i = 0.8/d_in at N = 20 (where Theorem 1 fails), and a
short horizon (10⁴ checks) for the simulations `certify` runs beside its certificate.
"""
import sys

n = int(sys.argv[1])
alpha, beta, sigma = float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
h, horizon = float(sys.argv[5]), float(sys.argv[6])


def cyc(v):
    return [v[i % 5] for i in range(n)]


edges = [[i + 1, (i + 1) % n + 1] for i in range(n)]
for o in range(0, n - 4, 5):
    edges += [[2 + o, 1 + o], [4 + o, 2 + o], [5 + o, 3 + o]]
print('[game]\nlower = 0.0\nupper = 16.0\n[game.cost]\nmodel = "spectrum_access"')
print('m = %s\nq = %s\nr = 20.0\nsnr_db = %s\nber_target = 1e-4\ntau = 1.0'
      % (cyc([5.7, 10.7, 10.3, 9.7, 15.0]), cyc([1.1, 1.2, 1.3, 1.4, 1.5]),
         cyc([12.0, 14.0, 15.0, 16.0, 18.0])))
print('[graph]\nedges = %s' % edges)
print('[algorithm]\nalpha = %r\nbeta = %r\nsigma = %s\neta = 10.0\nkappa = 1.075\nc = 1.0\n'
      'a = 0.05\ndelta0 = 1.0' % (alpha, beta, sigma))
print('[simulation]\nx0 = %s\nhorizon = %r\nstep = %r\ncheck_period = %r\nruns = 2\nseed = 2024'
      % (cyc([14.0, 12.0, 10.0, 4.0, 2.0]), horizon, h, h))
