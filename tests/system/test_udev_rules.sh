#!/bin/bash
# test_udev_rules.sh - systemd/60-mocapd.rules gives the Kinect v1 camera,
# motor and audio (045e:02ae, 02b0, 02ad), the Kinect for Windows camera
# (045e:02bf) and the GPIO chips to group mocapd with mode 0660: every
# device rule carries GROUP= and a MODE= with no bit for others, and the
# file itself is not world-writable.
cd "$(dirname "$0")/../.." || exit 1
. tests/lib.sh
rules=systemd/60-mocapd.rules
check "$rules exists" [ -f "$rules" ]
check "$rules is not world-writable (mode $(stat -c %a "$rules"))" \
	sh -c "[ \$(( 0$(stat -c %a "$rules") & 02 )) -eq 0 ]"
body=$(grep -vE '^[[:space:]]*(#|$)' "$rules")
n=$(echo "$body" | wc -l)
check "$n device rules" [ "$n" -ge 5 ]
bad=0
while IFS= read -r line; do
	mode=$(echo "$line" | sed -n 's/.*MODE="\([0-7]*\)".*/\1/p')
	group=$(echo "$line" | sed -n 's/.*GROUP="\([^"]*\)".*/\1/p')
	if [ "$mode" != 0660 ] || [ "$group" != mocapd ] ||
	   echo "$line" | grep -q 'uaccess\|OWNER='; then
		echo "# bad rule: $line"
		bad=$((bad + 1))
	fi
done <<<"$body"
check "every rule sets GROUP=\"mocapd\" MODE=\"0660\" and nothing wider ($bad bad)" [ "$bad" -eq 0 ]
for id in 02ae 02b0 02ad 02bf; do
	check "045e:$id has a rule" \
		grep -qE 'ATTR\{idVendor\}=="045e".*ATTR\{idProduct\}=="'$id'"' "$rules"
done
check "the gpiochip devices have a rule" grep -qE 'KERNEL=="gpiochip' "$rules"
done_testing
