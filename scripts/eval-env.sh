# Sourced by the evaluation scripts (eval-belief, eval-mcts, eval-trained, sweep, compact): the
# model preset `model` (MODEL, default authors), its results folder `res` (results/ for
# paper-text, results/<model>/ otherwise) and the zerodrive binary `bin` (ZERODRIVE_BIN, else
# the release build, built first).
model="${MODEL:-authors}"
res=results; [ "$model" = paper-text ] || res="results/$model"
bin="${ZERODRIVE_BIN:-target/release/zerodrive}"
[ -n "${ZERODRIVE_BIN:-}" ] || cargo build --release -q
