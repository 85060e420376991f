#!/bin/bash
# Run inside a fresh Debian 12 root by scripts/deb-install-test: installs /tmp/debs/N.deb with
# apt-get, runs the programs as an operator would, upgrades to N+1.deb and rolls back to N.deb
# with an edited configuration and a session store in place, then removes and purges.
# Prints one PASS/FAIL line per step and the summary line "N passed, N failed".
set -u
export DEBIAN_FRONTEND=noninteractive LC_ALL=C.UTF-8
pass=0 fail=0
step() {  # NAME COMMAND...: runs COMMAND, PASS if it exits 0
    local name=$1; shift
    local t0=$SECONDS out
    if out=$("$@" 2>&1); then
        echo "PASS  $name ($((SECONDS - t0)) s)"; pass=$((pass + 1))
    else
        echo "FAIL  $name"; echo "$out" | tail -n 25 | sed 's/^/      /'; fail=$((fail + 1))
    fi
    [ -z "${SHOW:-}" ] || echo "$out" | tail -n "$SHOW" | sed 's/^/      /'
}
state() {  # checksums, modes and owners of the session store and the operator's config
    (cd / && find var/lib/headbooth etc/headbooth -printf '%p %m %u:%g\n' 2>/dev/null | sort
     find var/lib/headbooth etc/headbooth -type f -exec sha256sum {} + 2>/dev/null | sort)
}
sessions() { (cd / && find var/lib/headbooth -type f -exec sha256sum {} + | sort); }
export -f state sessions

before=$(dpkg-query -W -f='${binary:Package}\n' | wc -l)
step "apt-get update" apt-get update -qq
step "apt-get install ./$(basename /tmp/debs/N.deb)" apt-get install -y -q --no-install-recommends /tmp/debs/N.deb
echo "      $(( $(dpkg-query -W -f='${binary:Package}\n' | wc -l) - before )) packages installed (headbooth and its dependencies; root had $before)"
SHOW=1 step "headbooth --version" headbooth --version
SHOW=2 step "headbooth config check (/etc/headbooth)" headbooth config check
SHOW=3 step "user, groups and directories from sysusers/tmpfiles" bash -c '
    id headbooth && getent group gpio && stat -c "%n %a %U:%G" /var/lib/headbooth /var/lib/headbooth/sessions /run/headbooth &&
    [ "$(stat -c %a:%U /var/lib/headbooth)" = 750:headbooth ] && id -nG headbooth | grep -qw gpio'
step "nothing enabled (no *.wants links)" bash -c '! ls /etc/systemd/system/*.wants/headbooth* 2>/dev/null | grep -q .'
step "headbooth fixtures synth (a generated pair)" headbooth fixtures synth --seed 1 --out /tmp/pair
SHOW=1 step "headbooth process on the generated pair" bash -c '
    headbooth process --fixture /tmp/pair --out /tmp/out --formats glb,dae,obj >/tmp/process.log 2>&1 || { cat /tmp/process.log; exit 1; }
    ls /tmp/out/head.glb /tmp/out/report.json >/dev/null && echo "outputs: $(ls /tmp/out | tr "\n" " ")"'
SHOW=4 step "systemd-analyze verify on the installed units" bash -c '
    out=$(systemd-analyze verify --man=no /lib/systemd/system/headbooth.service \
          /lib/systemd/system/headbooth-batch.service /lib/systemd/system/headbooth-batch.timer 2>&1); rc=$?
    echo "$out"; [ $rc -eq 0 ] && ! echo "$out" | grep -q headbooth && echo "verify: no finding in the headbooth units"'
SHOW=1 step "headbooth render of the result" bash -c '
    headbooth render --model /tmp/out/head.glb --out /tmp/render --frames 8 --size 480x360 --contact-sheet >/tmp/render.log 2>&1 ||
        { cat /tmp/render.log; exit 1; }
    [ -s /tmp/render/contact_sheet.png ] && echo "render: $(ls /tmp/render | wc -l) files, contact_sheet.png $(stat -c %s /tmp/render/contact_sheet.png) bytes"'

# An operator's edits and a session store, then upgrade N -> N+1 and roll back N+1 -> N.
sess=/var/lib/headbooth/sessions/2026-12-24/120000-abcdef
mkdir -p "$sess/output" /etc/headbooth/conf.d
cp /tmp/pair/front.png /tmp/pair/profile.png "$sess/" && cp -r /tmp/out/. "$sess/output/"
chown -R headbooth:headbooth /var/lib/headbooth/sessions/2026-12-24
sed -i '0,/^fps = 30$/s//fps = 25/' /etc/headbooth/headbooth.toml
printf '[display]\ncountdown = "5s"\n' > /etc/headbooth/conf.d/50-local.toml
state > /tmp/state.before
sessions > /tmp/sessions.before
SHOW=1 step "upgrade to ./$(basename /tmp/debs/N1.deb)" bash -c '
    apt-get install -y -q --no-install-recommends /tmp/debs/N1.deb >/tmp/upgrade.log 2>&1 || { cat /tmp/upgrade.log; exit 1; }
    dpkg-query -W -f="installed: \${Version}\n" headbooth'
step "upgrade kept the session store and the edited config" diff <(state) /tmp/state.before
SHOW=1 step "edited config still in force after the upgrade" bash -c '
    headbooth config check && headbooth config dump | grep -x "fps = 25" | head -1 | grep -q . && headbooth config dump | grep -x "countdown = \"5s\""'
SHOW=1 step "roll back to ./$(basename /tmp/debs/N.deb)" bash -c '
    apt-get install -y -q --no-install-recommends --allow-downgrades /tmp/debs/N.deb >/tmp/downgrade.log 2>&1 || { cat /tmp/downgrade.log; exit 1; }
    dpkg-query -W -f="installed: \${Version}\n" headbooth'
step "rollback kept the session store and the edited config" diff <(state) /tmp/state.before

SHOW=1 step "apt-get remove headbooth" bash -c 'apt-get remove -y -q headbooth >/tmp/remove.log 2>&1 || { cat /tmp/remove.log; exit 1; }; dpkg-query -W -f="state: \${db:Status-Status}\n" headbooth'
step "remove kept the sessions (and the config)" bash -c '
    [ ! -e /usr/bin/headbooth ] && diff <(sessions) /tmp/sessions.before && [ -f /etc/headbooth/headbooth.toml ]'
SHOW=1 step "apt-get purge headbooth" bash -c 'apt-get purge -y -q headbooth >/tmp/purge.log 2>&1 || { cat /tmp/purge.log; exit 1; }; dpkg-query -W -f="state: \${db:Status-Status}\n" headbooth 2>/dev/null || echo "state: unknown to dpkg"'
step "purge deleted the session store and the conffile" bash -c '[ ! -e /var/lib/headbooth ] && [ ! -e /etc/headbooth/headbooth.toml ]'
echo "Left after purge:"
(find / -xdev \( -path /tmp -o -path /proc -o -path /sys -o -path /dev \) -prune -o -name '*headbooth*' -print
 ls -d /etc/headbooth/conf.d/* 2>/dev/null
 getent passwd headbooth; getent group headbooth gpio
 echo "$(dpkg-query -W -f='${binary:Package}\n' | wc -l) packages (the dependencies stay until apt-get autoremove)") | sed 's/^/      /'
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
