#!/bin/bash
# test_trigger_gpiosim.sh - the trigger's libgpiod back end on a real
# kernel GPIO chip: gpio-sim (Linux >= 5.19, CONFIG_GPIO_SIM), set up
# through configfs with two named lines, BUTTON (input) and TALLY (output),
# then `test_trigger --gpiosim CHIP SYSFSDIR` drives the button's pull
# through sysfs and reads the tally back (docs/gpio.md).
# Skips (77) where gpio-sim cannot run, as on the build VM (docs/facts.md).
cd "$(dirname "$0")/../.." || exit 1
. tests/lib.sh
T=${BUILD:-build}/tests/daemon/test_trigger
if [ ! -x "$T" ]; then
	echo "FAIL - $T is not built"; echo "0 passed, 1 failed"; exit 1
fi
[ "$(id -u)" -eq 0 ] || skip "gpio-sim needs root (configfs)"
cfs=/sys/kernel/config
if [ ! -d $cfs/gpio-sim ]; then
	modprobe gpio-sim 2>/dev/null || true
	grep -q " $cfs " /proc/mounts || mount -t configfs none $cfs 2>/dev/null || true
fi
[ -d $cfs/gpio-sim ] || skip "no gpio-sim here (needs CONFIG_GPIO_SIM and configfs; this kernel has neither)"

sim=$cfs/gpio-sim/mocap-test-$$
cleanup() {
	[ -d "$sim" ] || return
	echo 0 >"$sim/live" 2>/dev/null
	rmdir "$sim/bank0/line0" "$sim/bank0/line1" "$sim/bank0" "$sim" 2>/dev/null
}
trap cleanup EXIT
mkdir "$sim" "$sim/bank0" "$sim/bank0/line0" "$sim/bank0/line1" || skip "cannot create $sim"
echo 4 >"$sim/bank0/num_lines"
echo BUTTON >"$sim/bank0/line0/name"
echo TALLY >"$sim/bank0/line1/name"
echo 1 >"$sim/live" || skip "gpio-sim refused to go live"
chip=$(cat "$sim/bank0/chip_name")
dev=$(cat "$sim/dev_name")
dir=/sys/devices/platform/$dev/$chip
check "gpio-sim chip $chip is live with sysfs at $dir" [ -e "$dir/sim_gpio0/pull" ]
out=$("$T" --gpiosim "$chip" "$dir" 2>&1); rc=$?
echo "$out" | grep -vE '^[0-9]+ passed, [0-9]+ failed'
line=$(echo "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -n 1)
p=$(echo "$line" | sed -n 's/^\([0-9]*\) passed.*/\1/p')
f=$(echo "$line" | sed -n 's/.* \([0-9]*\) failed.*/\1/p')
passed=$((passed + ${p:-0})); failed=$((failed + ${f:-0}))
check "test_trigger --gpiosim exits 0 (rc $rc)" [ "$rc" -eq 0 ]
done_testing
