"""Random linear-quadratic game files for the tables of proofs/certify.md §10-§11.

    python3 gen_lq.py N SEED ALPHA BETA SIGMA > file.toml

A directed ring through every player plus each other edge with probability 3/N (Python's
`random.Random(SEED)`), M = G Gᵀ/N + I with G standard normal (strongly monotone), x* drawn in
[-5, 5]^N and b = -M x* (interior for the box [-10, 10]), and the algorithm's α, β, σ_i = SIGMA
(for example "1e-4/d_in").
"""
import random
import sys

n, seed = int(sys.argv[1]), int(sys.argv[2])
alpha, beta, sigma = float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
r = random.Random(seed)
g = [[r.gauss(0, 1) for _ in range(n)] for _ in range(n)]
m = [[sum(g[i][k] * g[j][k] for k in range(n)) / n + (1.0 if i == j else 0.0)
      for j in range(n)] for i in range(n)]
xs = [r.uniform(-5, 5) for _ in range(n)]
b = [-sum(m[i][j] * xs[j] for j in range(n)) for i in range(n)]
edges = [[i + 1, (i + 1) % n + 1] for i in range(n)]
for i in range(n):
    for j in range(n):
        if i != j and j != (i + 1) % n and r.random() < 3.0 / n:
            edges.append([i + 1, j + 1])
print('[game]\nlower = -10.0\nupper = 10.0\n[game.cost]\nmodel = "linear_quadratic"')
print('matrix = %s\noffset = %s\n[graph]\nedges = %s' % (m, b, edges))
print('[algorithm]\nalpha = %r\nbeta = %r\nsigma = "%s"\neta = 10.0\nkappa = 1.075\nc = 1.0\na = 0.05'
      % (alpha, beta, sigma))
print('[simulation]\nx0 = %s\nhorizon = 20.0\nruns = 2\nseed = 1' % ([0.0] * n))
