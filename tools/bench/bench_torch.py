#!/usr/bin/env python3
"""bench_torch.py — the same RCAC update network work written with PyTorch, for a side-by-side comparison with
`rcac-bench nn`. It is a benchmark only (random data, stand-in loss gradients of the right shapes, like
rcac-bench nn) and never part of training. Needs Debian's python3-torch; exits 0 with a message without it.

    python3 tools/bench/bench_torch.py [--batch 128] [--size 84] [--threads 2] [--cycles 5] [--bf16] [--json]

--bf16 runs the forward passes under PyTorch's own CPU mixed precision (torch.autocast("cpu", dtype=bfloat16):
bf16 operands into oneDNN's kernels, fp32 master weights and optimiser), the counterpart of rcac's
`precision: bf16`; losses are taken in fp32.

Run it with GLIBC_TUNABLES=glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=4294967296 for the
"tuned" figure (glibc then keeps freed blocks instead of returning them to the kernel each step)."""
import argparse, json, os, statistics, sys, time

try:
    import torch
    import torch.nn as nn
    import torch.nn.functional as F
except ImportError:
    print("bench_torch: PyTorch is not installed (apt-get install python3-torch); nothing measured")
    sys.exit(0)


class LayerNorm32(nn.LayerNorm):  # in fp32 under autocast too, as rcac keeps it (PyTorch 1.13 has no bf16 rule)
    def forward(self, x):
        return F.layer_norm(x.float(), self.normalized_shape, self.weight, self.bias, self.eps)


class Encoder(nn.Module):
    def __init__(self, c, size, filters=32, feat=50):
        super().__init__()
        self.convs = nn.ModuleList([nn.Conv2d(c, filters, 3, stride=2)] +
                                   [nn.Conv2d(filters, filters, 3, stride=1) for _ in range(3)])
        h = (size - 3) // 2 + 1 - 6
        self.out_dim = filters * h * h
        self.head = nn.Sequential(nn.Linear(self.out_dim, feat), LayerNorm32(feat), nn.Tanh())

    def conv(self, x):
        for c in self.convs:
            x = F.relu(c(x))
        return x.flatten(1)

    def forward(self, x):
        return self.head(self.conv(x))


class Decoder(nn.Module):
    def __init__(self, c, size, filters=32, feat=50):
        super().__init__()
        self.h = (size - 3) // 2 + 1 - 6
        self.fc = nn.Linear(feat, filters * self.h * self.h)
        self.deconvs = nn.ModuleList([nn.ConvTranspose2d(filters, filters, 3, stride=1) for _ in range(3)] +
                                     [nn.ConvTranspose2d(filters, c, 3, stride=2, output_padding=1)])

    def forward(self, z):
        x = F.relu(self.fc(z)).view(z.shape[0], -1, self.h, self.h)
        for d in self.deconvs[:-1]:
            x = F.relu(d(x))
        return self.deconvs[-1](x)


class Actor(nn.Module):  # own head on the encoder's detached conv features
    def __init__(self, conv_dim, a, feat=50, hidden=1024):
        super().__init__()
        self.head = nn.Sequential(nn.Linear(conv_dim, feat), LayerNorm32(feat), nn.Tanh())
        self.mlp = nn.Sequential(nn.Linear(feat, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                                 nn.Linear(hidden, 2 * a))

    def forward(self, conv):
        mu, log_std = self.mlp(self.head(conv)).chunk(2, dim=-1)
        log_std = -10 + 6 * (torch.tanh(log_std) + 1)
        noise = torch.randn_like(mu)
        pi = mu + noise * log_std.exp()
        log_pi = (-0.5 * noise.pow(2) - log_std).sum(-1, keepdim=True)
        a = torch.tanh(pi)
        log_pi = log_pi - torch.log(F.relu(1 - a.pow(2)) + 1e-6).sum(-1, keepdim=True)
        return a, log_pi


class Critic(nn.Module):
    def __init__(self, a, feat=50, hidden=1024):
        super().__init__()
        def q():
            return nn.Sequential(nn.Linear(feat + a, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                                 nn.Linear(hidden, 1))
        self.q1, self.q2 = q(), q()

    def forward(self, z, a):
        x = torch.cat([z, a], dim=-1)
        return self.q1(x), self.q2(x)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--size", type=int, default=84)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--action-dim", type=int, default=2)
    ap.add_argument("--cycles", type=int, default=5)
    ap.add_argument("--bf16", action="store_true", help="forward passes under torch.autocast(cpu, bfloat16)")
    ap.add_argument("--json", action="store_true")
    o = ap.parse_args()
    amp = lambda: torch.autocast("cpu", dtype=torch.bfloat16, enabled=o.bf16)
    torch.set_num_threads(o.threads)
    torch.manual_seed(0)
    B, A, C = o.batch, o.action_dim, 9
    enc, dec = Encoder(C, o.size), Decoder(C, o.size)
    enc_t = Encoder(C, o.size)
    task_q, cure_q, task_qt, cure_qt = Critic(A), Critic(A), Critic(A), Critic(A)
    task_pi, cure_pi = Actor(enc.out_dim, A), Actor(enc.out_dim, A)
    enc_t.load_state_dict(enc.state_dict())
    task_qt.load_state_dict(task_q.state_dict())
    cure_qt.load_state_dict(cure_q.state_dict())
    opt = lambda params, **kw: torch.optim.Adam(params, lr=1e-3, **kw)
    enc_rae_opt, dec_opt = opt(enc.parameters()), opt(dec.parameters(), weight_decay=1e-7)
    task_q_opt = opt(list(task_q.parameters()) + list(enc.parameters()))
    cure_q_opt = opt(list(cure_q.parameters()) + list(enc.parameters()))
    task_pi_opt, cure_pi_opt = opt(task_pi.parameters()), opt(cure_pi.parameters())
    obs = torch.rand(B, C, o.size, o.size)
    nxt = torch.rand(B, C, o.size, o.size)
    act = torch.rand(B, A) * 2 - 1
    r = torch.rand(B, 1)

    def rae():
        with amp():
            z = enc(obs)
            rec = dec(z)
        z = z.float()
        loss = F.mse_loss(rec.float(), obs) + 1e-6 * (0.5 * z.pow(2).sum(1)).mean()
        enc_rae_opt.zero_grad(); dec_opt.zero_grad()
        loss.backward()
        enc_rae_opt.step(); dec_opt.step()

    def critic(q, qt, pi, q_opt):
        with torch.no_grad(), amp():
            a2, lp2 = pi(enc.conv(nxt))
            t1, t2 = qt(enc_t(nxt), a2)
            y = (r + 0.99 * (torch.min(t1, t2) - 0.1 * lp2)).float()
        with amp():
            q1, q2 = q(enc(obs), act)
        loss = F.mse_loss(q1.float(), y) + F.mse_loss(q2.float(), y)
        q_opt.zero_grad()
        loss.backward()
        q_opt.step()

    def actor(q, pi, pi_opt):
        with amp():
            conv = enc.conv(obs).detach()
            z = enc.head(conv).detach()
            a, lp = pi(conv)
            q1, q2 = q(z, a)
        loss = (0.1 * lp.float() - torch.min(q1.float(), q2.float())).mean()
        pi_opt.zero_grad()
        loss.backward()
        pi_opt.step()

    def soft(net, tgt, tau):
        with torch.no_grad():
            for p, t in zip(net.parameters(), tgt.parameters()):
                t.data.mul_(1 - tau).add_(tau * p.data)

    def update(even):
        rae()
        critic(task_q, task_qt, task_pi, task_q_opt)
        if even:
            actor(task_q, task_pi, task_pi_opt)
        critic(cure_q, cure_qt, cure_pi, cure_q_opt)
        if even:
            actor(cure_q, cure_pi, cure_pi_opt)
            soft(task_q, task_qt, 0.01); soft(cure_q, cure_qt, 0.01); soft(enc, enc_t, 0.05)

    update(False); update(True)  # warm-up
    cycles = []
    for _ in range(o.cycles):
        t0 = time.perf_counter(); update(False); t1 = time.perf_counter(); update(True); t2 = time.perf_counter()
        cycles.append(((t1 - t0) + (t2 - t1)) * 500.0)
    with torch.no_grad(), amp():  # batch-1 inference: conv trunk + actor
        x1 = torch.rand(1, C, o.size, o.size)
        task_pi(enc.conv(x1))
        t0 = time.perf_counter()
        for _ in range(50):
            task_pi(enc.conv(x1))
        infer = (time.perf_counter() - t0) * 1000 / 50
    out = {"full_update_ms": statistics.median(cycles), "full_update_min_ms": min(cycles), "infer_b1_ms": infer,
           "threads": o.threads, "batch": B, "size": o.size, "torch": torch.__version__,
           "precision": "bf16 (autocast)" if o.bf16 else "fp32",
           "glibc_tunables": os.environ.get("GLIBC_TUNABLES", "")}
    if o.json:
        print(json.dumps(out))
    else:
        print(f"PyTorch {torch.__version__} ({out['precision']}), {o.threads} threads, batch {B}, {o.size}x{o.size}: full update "
              f"{out['full_update_ms']:.1f} ms (median of {o.cycles} cycles, best {out['full_update_min_ms']:.1f}), "
              f"batch-1 inference {infer:.3f} ms" + ("  [GLIBC_TUNABLES set]" if out["glibc_tunables"] else ""))


if __name__ == "__main__":
    main()
