#!/bin/bash
# Time budgets, old binary against new: the wall time of the whole process under --time T.
# Usage: OLD=/path/to/old/caustic [NEW=target/release/caustic] bash bench/budget_table.sh
cd "$(dirname "$0")/.."; S=scenes; OLD=${OLD:?set OLD to the old caustic binary}; NEW=${NEW:-target/release/caustic}
run() { # bin label scene args...
  local bin=$1; shift; local t0=$(date +%s.%N)
  local msg=$($bin render "$@" --threads 2 -q -o /tmp/bt.pfm 2>&1 | grep "caustic:" | tail -1)
  local t1=$(date +%s.%N)
  echo "$(echo "$t1 - $t0" | bc) | $msg"
}
for cfg in "fog_caustic.xml --integrator photonmapper -P volume_estimate=raymarch -D res=128 --time 10" \
           "fog_caustic.xml --integrator photonmapper -P volume_estimate=raymarch -D res=128 --time 30" \
           "fog_caustic.xml --integrator photonmapper -P volume_estimate=bre -D res=128 --time 10" \
           "fog_caustic.xml --integrator photonmapper -P volume_estimate=bre -D res=128 --time 30" \
           "cornell_caustic.xml --integrator photonmapper -D res=256 --time 10" \
           "fog_caustic.xml --integrator volpath -D res=128 --time 10"; do
  set -- $cfg; sc=$1; shift
  echo "== $sc $*"
  echo -n "old: "; run $OLD $S/$sc "$@"
  echo -n "new: "; run $NEW $S/$sc "$@"
done
