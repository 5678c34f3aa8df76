#!/usr/bin/env bash
# Side-by-side LSTM inference throughput: torch (when installed) vs mocap-model's fused
# path and candle's stock path, same shapes, same thread counts.
#
#   scripts/bench_lstm_side_by_side.sh [threads...]      (default: 1 2)
# Environment: PYTHON (default python3), WINDOWS (3000), FRAMES (10), FEATURES (120),
# HIDDEN (256), LAYERS (3), FC (256), CLASSES (39), REPS (3), STOCK=0 to skip candle stock.
# Uses training/scripts/bench_torch_lstm.py when it exists, else an inline torch script of
# the same network (LSTM stack, last true frame, fc1, BatchNorm1d eval, ReLU, fc2, softmax).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
W=${WINDOWS:-3000} T=${FRAMES:-10} F=${FEATURES:-120} H=${HIDDEN:-256} L=${LAYERS:-3}
FC=${FC:-256} C=${CLASSES:-39} REPS=${REPS:-3}
THREADS=("$@"); [ ${#THREADS[@]} -eq 0 ] && THREADS=(1 2)
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$PWD/target}
cargo build --release -q -p mocap-model --example bench_lstm
BIN=$CARGO_TARGET_DIR/release/examples/bench_lstm

torch_bench() {
  local th=$1
  if [ -f training/scripts/bench_torch_lstm.py ]; then
    "$PYTHON" training/scripts/bench_torch_lstm.py --windows "$W" --T "$T" --F "$F" \
      --hidden "$H" --layers "$L" --fc "$FC" --classes "$C" --threads "$th" --repeat "$REPS"
  else
    "$PYTHON" - "$W" "$T" "$F" "$H" "$L" "$FC" "$C" "$th" "$REPS" <<'PY'
import sys, time, torch, torch.nn as nn
W, T, F, H, L, FC, C, th, reps = map(int, sys.argv[1:])
torch.set_num_threads(th)
class Net(nn.Module):
    def __init__(s):
        super().__init__()
        s.lstm = nn.LSTM(F, H, num_layers=L, batch_first=True)
        s.fc1 = nn.Linear(H, FC); s.bn = nn.BatchNorm1d(FC); s.fc2 = nn.Linear(FC, C)
    def forward(s, x, lengths):
        pk = nn.utils.rnn.pack_padded_sequence(x, lengths, batch_first=True, enforce_sorted=False)
        out, _ = s.lstm(pk)
        out, _ = nn.utils.rnn.pad_packed_sequence(out, batch_first=True, total_length=x.shape[1])
        last = out[torch.arange(x.shape[0]), lengths - 1]
        return torch.softmax(s.fc2(torch.relu(s.bn(s.fc1(last)))), -1)
m = Net().eval(); x = torch.randn(W, T, F); lengths = torch.full((W,), T)
best = float("inf")
with torch.inference_mode():
    m(x[:64], lengths[:64])
    for _ in range(reps):
        t0 = time.perf_counter(); m(x, lengths); best = min(best, time.perf_counter() - t0)
flops = 2.0 * W * T * 4 * H * (F + (L - 1) * H + L * H)
print(f"torch-{torch.__version__} threads={th} windows/s={W / best:.0f} seconds={best:.3f} GFLOP/s={flops / best / 1e9:.1f}")
PY
  fi
}

have_torch=0
"$PYTHON" -c "import torch" 2>/dev/null && have_torch=1
echo "shapes: windows=$W frames=$T features=$F hidden=$H layers=$L fc=$FC classes=$C (best of $REPS)"
for th in "${THREADS[@]}"; do
  if [ $have_torch = 1 ]; then torch_bench "$th"; else echo "torch not installed ($PYTHON): skipped"; fi
  RAYON_NUM_THREADS=$th "$BIN" --windows "$W" --frames "$T" --features "$F" --hidden "$H" \
    --layers "$L" --fc "$FC" --classes "$C" --threads "$th" --reps "$REPS"
  if [ "${STOCK:-1}" != 0 ]; then
    RAYON_NUM_THREADS=$th "$BIN" --windows "$W" --frames "$T" --features "$F" --hidden "$H" \
      --layers "$L" --fc "$FC" --classes "$C" --threads "$th" --reps 1 --backend candle
  fi
done
