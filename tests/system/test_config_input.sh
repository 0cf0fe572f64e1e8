#!/bin/bash
# test_config_input.sh - the configuration file is input: a directory, a
# FIFO, /dev/zero, /dev/urandom, an oversized or binary file is refused by
# --check-config quickly and with a clear message (nothing echoed raw to
# the terminal), at start-up, and on SIGHUP, where the running
# configuration stays and the daemon keeps streaming.
cd "$(dirname "$0")/../.."
. tests/lib.sh
in_private_netns "$0"
tmp=$(mktemp -d)
mkfifo "$tmp/fifo"
head -c 100000 /dev/urandom >"$tmp/random.conf"
printf '[mocapd]\nsource = sim\n\033]0;pwned\007\n' >"$tmp/escape.conf"
has_ctrl() { LC_ALL=C grep -q -P '[\x00-\x08\x0b-\x1f\x7f]' "$1"; }
for c in "$tmp:is a directory" "$tmp/fifo:is a FIFO" \
	"/dev/zero:is a character device" "/dev/urandom:is a character device" \
	"$tmp/random.conf:expected a configuration file of at most" \
	"$tmp/escape.conf:escape.conf:3: byte 1 of the line is 0x1b"; do
	path=${c%%:*}; want=${c#*:}
	start=$(date +%s%N)
	timeout 5 "$BIN/mocapd" --check-config --config "$path" >"$tmp/out" 2>&1; rc=$?
	ms=$(( ($(date +%s%N) - start) / 1000000 ))
	check "--check-config $path: exit 2 in $ms ms, '$want' ($(head -c 160 "$tmp/out"))" \
		bash -c '[ "$1" -eq 2 ] && [ "$2" -lt 2000 ] && grep -q -F -- "$3" "$0"' "$tmp/out" "$rc" "$ms" "$want"
	check "... and nothing raw from it on the terminal" bash -c '! LC_ALL=C grep -q -P "[\x00-\x08\x0b-\x1f\x7f]" "$0"' "$tmp/out"
done
# At start-up as well: the daemon does not run on defaults.
timeout 5 "$BIN/mocapd" --config "$tmp" --foreground --duration 1 >"$tmp/out" 2>&1; rc=$?
check "starting with a directory as the config exits 2 ($rc)" [ "$rc" -eq 2 ]
# SIGHUP: the running configuration stays and frames keep flowing.
printf '[mocapd]\nsource = sim\nlcm_url = %s\n' "$LCM_TEST_URL" >"$tmp/good.conf"
"$BIN/mocapd" --config "$tmp/good.conf" --foreground --duration 20 2>"$tmp/d.log" &
pid=$!
sleep 2
cp "$tmp/good.conf" "$tmp/keep.conf"
n=0
for bad in dir zero fifo; do
	rm -rf "$tmp/good.conf"
	case $bad in
	dir) mkdir "$tmp/good.conf" ;;
	zero) ln -s /dev/zero "$tmp/good.conf" ;;
	fifo) mkfifo "$tmp/good.conf" ;;
	esac
	kill -HUP "$pid"
	n=$((n + 1))
	for i in $(seq 50); do	# the loop takes the signal at its next turn
		got=$(grep -c "reload refused: .*good.conf: is a" "$tmp/d.log")
		[ "$got" -ge "$n" ] && break
		sleep 0.1
	done
	check "SIGHUP with the config now a $bad: refused, logged ($got of $n)" [ "$got" -eq "$n" ]
	check "... and mocapd still runs" kill -0 "$pid"
	rm -rf "$tmp/good.conf"; cp "$tmp/keep.conf" "$tmp/good.conf"
done
"$BIN/mocap-watch" --lcm-url "$LCM_TEST_URL" --duration 1 --quiet --summary >"$tmp/w.txt" 2>&1
check "skeletons still flow after the refused reloads ($(head -c 120 "$tmp/w.txt"))" \
	grep -q 'received=[1-9]' "$tmp/w.txt"
kill -HUP "$pid"
for i in $(seq 50); do grep -q "configuration reloaded" "$tmp/d.log" && break; sleep 0.1; done
check "a good config still reloads after them" grep -q "configuration reloaded" "$tmp/d.log"
kill -TERM "$pid"
for i in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
kill -KILL "$pid" 2>/dev/null	# a daemon stuck in a read does not hang the test
wait "$pid"; rc=$?
check "mocapd stops cleanly (exit $rc)" [ "$rc" -eq 0 ]
check "the log holds no raw control bytes" bash -c '! LC_ALL=C grep -q -P "[\x00-\x08\x0b-\x1f\x7f]" "$0"' "$tmp/d.log"
sed 's/^/# /' "$tmp/d.log"
rm -rf "$tmp"
done_testing
