#!/usr/bin/env bash
# Coverage-guided fuzzing of dsh-proto: cargo-afl builds the targets instrumented (on stable
# Rust), Debian's AFL++ fuzzes them (afl-fuzz) and measures coverage (afl-showmap).
#
#   fuzz/run.sh [SECONDS_PER_TARGET] [TARGET...]     (default 60 s, all four targets)
#
# FUZZ_JOBS targets run at once (default 2, one per core). Prints, per target, executions
# (total and per second), AFL's map density and edges found, and the edges the seed corpus
# alone reaches beside those of the corpus after fuzzing. Exits 1 if any target crashed or
# truly hung, after printing each such input (hex and base64) and what the target says when
# it is replayed. Installs what it lacks: afl++ (apt, as root) and cargo-afl (crates.io).
set -euo pipefail
cd "$(dirname "$0")"

SECONDS_PER_TARGET=${1:-60}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(p2os_stream p2os_packet jde_line line_splitter)
JOBS=${FUZZ_JOBS:-2}
AFL_RS=0.18.2 # the afl crate in Cargo.toml and cargo-afl must agree
started=$(date +%s)

# Debian's AFL++: afl-fuzz, afl-showmap and the runtime the instrumented code links.
if ! command -v afl-fuzz >/dev/null || [ ! -f /usr/lib/afl/afl-compiler-rt.o ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        echo "fuzz: installing afl++ (Debian)"
        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq afl++ >/dev/null
    else
        echo "fuzz: afl-fuzz is missing: apt-get install afl++" >&2
        exit 1
    fi
fi
# cargo-afl only as the build wrapper (instrumentation flags, the runtime to link). DOCS_RS
# keeps its installer from building its own AFL++ from source; a debug build installs in half
# the time and is as good for a wrapper.
if ! cargo afl --version 2>/dev/null | grep -q "^cargo-afl $AFL_RS"; then
    echo "fuzz: installing cargo-afl $AFL_RS"
    DOCS_RS=1 cargo install cargo-afl --version "$AFL_RS" --locked --debug --quiet
fi
# cargo-afl links the runtime at $XDG_DATA_HOME/afl.rs/rustc-VERSION-HASH/afl.rs-VERSION/:
# a data directory of our own holding Debian's, so that the runtime matches Debian's afl-fuzz
# and nothing of the user's is touched.
export XDG_DATA_HOME="$PWD/target/afl-data"
release=$(rustc -vV | sed -n 's/^release: //p')
hash=$(rustc -vV | sed -n 's/^commit-hash: //p' | cut -c1-7)
rustc_dir="rustc-$release"
[ -z "$hash" ] || [ "$hash" = unknown ] || rustc_dir="$rustc_dir-$hash"
runtime_dir="$XDG_DATA_HOME/afl.rs/$rustc_dir/afl.rs-$AFL_RS/afl-llvm"
mkdir -p "$runtime_dir"
cp -f /usr/lib/afl/afl-compiler-rt.o "$runtime_dir/"

echo "fuzz: building ${TARGETS[*]} (cargo afl build --release)"
bins=()
for t in "${TARGETS[@]}"; do bins+=(--bin "$t"); done
cargo afl build --release --features afl --quiet "${bins[@]}"

export AFL_SKIP_CPUFREQ=1 AFL_NO_AFFINITY=1 AFL_NO_UI=1 AFL_FAST_CAL=1
export AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_SHUFFLE_QUEUE=0
dict_of() {
    case "$1" in
    p2os_*) echo dict/p2os.dict ;;
    *) echo dict/jde.dict ;;
    esac
}
run_one() {
    local t=$1
    rm -rf "out/$t"
    mkdir -p "out/$t"
    # -t: a time-out far above these targets' microseconds, so a loaded machine does not
    # make hangs of slow runs; hangs are replayed below before they count.
    afl-fuzz -i "corpus/$t" -o "out/$t" -V "$SECONDS_PER_TARGET" -t 2000 -x "$(dict_of "$t")" \
        -- "target/release/$t" >"out/$t.log" 2>&1
}
echo "fuzz: ${SECONDS_PER_TARGET} s per target, $JOBS at once"
failed_to_run=()
for ((i = 0; i < ${#TARGETS[@]}; i += JOBS)); do
    pids=()
    for t in "${TARGETS[@]:i:JOBS}"; do
        run_one "$t" &
        pids+=("$!:$t")
    done
    for p in "${pids[@]}"; do
        wait "${p%%:*}" || failed_to_run+=("${p#*:}")
    done
done

field() { sed -n "s/^$2 *: *//p" "out/$1/default/fuzzer_stats" | head -1; }
# Edges reached by every input of a directory together (afl-showmap -C).
edges() {
    afl-showmap -C -i "$2" -o /dev/null -t 2000 -- "target/release/$1" 2>&1 |
        sed -n 's/.*coverage of \([0-9]*\) edges.* out of \([0-9]*\) .*/\1 \2/p' | tail -1
}
hex_and_base64() {
    local f=$1 size
    size=$(wc -c <"$f")
    echo "    $size bytes; hex:"
    od -A d -t x1z -v "$f" | head -n 64 | sed 's/^/      /'
    [ "$size" -le 1024 ] || echo "      ... (hex cut at 1 KiB)"
    [ "$size" -gt 65536 ] || echo "    base64: $(base64 -w0 "$f")"
}

declare -A failed=()
printf '\n%-14s %12s %9s %8s %11s %15s %15s %7s %6s\n' target executions "exec/s" "map %" "edges" "seed edges" "fuzzed edges" crashes hangs
for t in "${TARGETS[@]}"; do
    if [ ! -f "out/$t/default/fuzzer_stats" ]; then
        printf '%-14s did not run; its log:\n' "$t"
        tail -n 30 "out/$t.log" | sed 's/^/    /'
        failed[$t]=1
        continue
    fi
    execs=$(field "$t" execs_done)
    secs=$(field "$t" run_time)
    per_s=$(awk -v e="$execs" -v s="$secs" 'BEGIN { printf "%.0f", (s > 0 ? e / s : 0) }')
    found=$(field "$t" edges_found)
    total=$(field "$t" total_edges)
    read -r seed_e seed_tot <<<"$(edges "$t" "corpus/$t")"
    read -r fuzz_e _ <<<"$(edges "$t" "out/$t/default/queue")"
    crashes=$(find "out/$t/default/crashes" -name 'id:*' -type f | wc -l)
    hangs=$(find "out/$t/default/hangs" -name 'id:*' -type f | wc -l)
    printf '%-14s %12s %9s %8s %11s %15s %15s %7s %6s\n' "$t" "$execs" "$per_s" "$(field "$t" bitmap_cvg)" \
        "$found/$total" "$seed_e/$seed_tot" "$fuzz_e/$seed_tot" "$crashes" "$hangs"
done
for t in "${TARGETS[@]}"; do
    [ -d "out/$t/default" ] || continue
    for f in "out/$t/default/crashes"/id:*; do
        [ -f "$f" ] || continue
        failed[$t]=1
        echo
        echo "fuzz: CRASH in $t: $f"
        hex_and_base64 "$f"
        echo "    replayed (target/release/$t < input):"
        (timeout 10 "target/release/$t" <"$f" || true) 2>&1 | grep -v -e '^\s*$' -e ' Aborted ' |
            tail -n 15 | sed 's/^/      /'
    done
    for f in "out/$t/default/hangs"/id:*; do
        [ -f "$f" ] || continue
        if timeout 10 "target/release/$t" <"$f" >/dev/null 2>&1; then
            echo "fuzz: $t: $f timed out under afl-fuzz but replays at once (a loaded machine)"
            continue
        fi
        failed[$t]=1
        echo
        echo "fuzz: HANG in $t (still running after 10 s on replay): $f"
        hex_and_base64 "$f"
    done
done
for t in "${failed_to_run[@]}"; do
    echo "fuzz: afl-fuzz $t exited with an error; the end of out/$t.log:"
    tail -n 20 "out/$t.log" | sed 's/^/    /'
    failed[$t]=1
done
echo
echo "fuzz: $(($(date +%s) - started)) s in all; outputs in fuzz/out/"
# A target passes when it ran and found no crash and no true hang.
echo "fuzz: $((${#TARGETS[@]} - ${#failed[@]})) passed, ${#failed[@]} failed"
[ ${#failed[@]} -eq 0 ]
