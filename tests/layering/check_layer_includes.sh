#!/usr/bin/env bash
# Which room may include which (docs/architecture.md, "Layers and what may include what"), checked on every
# #include line of the rooms below. An include is resolved as the compiler would find it: next to the file
# first, then each room's include roots; whatever resolves to no file of ours (standard and third-party
# headers) is not this test's business (check_core_includes.sh restricts common/ and hal/ further).
#   common/, hal/    nothing from host/, sim_hal/ or firmware/
#   firmware/app/    nothing from firmware/boards/, firmware/test/, host/ or sim_hal/
#   sim_hal/         nothing from host/ or firmware/
#   host/            nothing from firmware/boards/ or firmware/test/ (firmware/app, the leader application that
#                    the simulator runs, it may include)
# A violation fails the test with the file, the line and the room the header lives in.
#   usage: check_layer_includes.sh REPO_ROOT     checks the tree
#          check_layer_includes.sh --self-test   proves that each rule catches a planted violation
set -u

# The room of a header path relative to the repository root, into $ROOM (no subshells: ~1000 lines a run).
room_of() {
  case $1 in
    common/*) ROOM=common ;;
    hal/*) ROOM=hal ;;
    sim_hal/*) ROOM=sim_hal ;;
    host/*) ROOM=host ;;
    firmware/app/*) ROOM=firmware/app ;;
    firmware/boards/*) ROOM=firmware/boards ;;
    firmware/test/*) ROOM=firmware/test ;;
    *) ROOM=other ;;
  esac
}

# Rooms a file of room $1 must not include, into $FORBIDDEN (space-delimited, with spaces at both ends).
forbidden_for() {
  case $1 in
    common | hal) FORBIDDEN=" host sim_hal firmware/app firmware/boards firmware/test " ;;
    firmware/app) FORBIDDEN=" firmware/boards firmware/test host sim_hal " ;;
    sim_hal) FORBIDDEN=" host firmware/app firmware/boards firmware/test " ;;
    host) FORBIDDEN=" firmware/boards firmware/test " ;;
    *) FORBIDDEN=" " ;;
  esac
}

# a/b/../c -> a/c, into $NORMAL.
normalise() {
  local IFS=/ part
  local -a out=()
  for part in $1; do
    case $part in
      "" | .) ;;
      ..) [ ${#out[@]} -gt 0 ] && unset 'out[${#out[@]}-1]' ;;
      *) out+=("$part") ;;
    esac
  done
  NORMAL="${out[*]}"
}

check_tree() {
  local root=$1 bad=0 files=0 includes=0
  # The include roots of the build (CMake's include directories), in the order the compiler searches them.
  local roots=(common/include hal/include sim_hal/include host/src firmware firmware/app firmware/test)
  local b
  for b in "$root"/firmware/boards/*/; do b=${b%/}; roots+=("${b#"$root"/}"); done
  local include_re='^([0-9]+):[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]([^>"]+)[>"]'
  local f rel dir room line number inc target r
  while IFS= read -r f; do
    files=$((files + 1))
    rel=${f#"$root"/}
    dir=${rel%/*}
    room_of "$rel"
    room=$ROOM
    forbidden_for "$room"
    while IFS= read -r line; do
      [[ $line =~ $include_re ]] || continue
      number=${BASH_REMATCH[1]}
      inc=${BASH_REMATCH[2]}
      includes=$((includes + 1))
      target=""
      if [ -f "$root/$dir/$inc" ]; then
        target="$dir/$inc"
      else
        for r in "${roots[@]}"; do
          if [ -f "$root/$r/$inc" ]; then target="$r/$inc"; break; fi
        done
      fi
      [ -n "$target" ] || continue
      normalise "$target"
      room_of "$NORMAL"
      if [[ $FORBIDDEN == *" $ROOM "* ]]; then
        echo "FAIL $rel:$number: #include \"$inc\" is $NORMAL, in $ROOM/, which $room/ must not include"
        bad=$((bad + 1))
      fi
    done < <(grep -nE '^[[:space:]]*#[[:space:]]*include' "$f")
  done < <(find "$root/common" "$root/hal" "$root/sim_hal" "$root/host" "$root/firmware/app" \
                \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) | sort)
  if [ "$files" -lt 20 ] || [ "$includes" -lt 100 ]; then
    echo "FAIL: only $files files and $includes include lines found under $root: wrong root?"
    return 1
  fi
  local verdict="every include allowed"
  [ "$bad" = 0 ] || verdict="$bad violation(s)"
  echo "$files files, $includes include lines checked: $verdict"
  [ "$bad" = 0 ]
}

# Plants one violation per rule in a copy of a minimal tree and expects each to be reported by file and line.
self_test() {
  local tmp status=0
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' RETURN
  mkdir -p "$tmp"/{common/include/airec/core,hal/include/airec/hal,sim_hal/include/airec/sim,host/src/sim} \
           "$tmp"/firmware/{app,test,boards/stm32g474}
  : >"$tmp/firmware/boards/stm32g474/board.hpp"
  : >"$tmp/firmware/test/leader_arm_table.hpp"
  : >"$tmp/firmware/app/leader_app.hpp"
  : >"$tmp/host/src/sim/leader_session.hpp"
  : >"$tmp/sim_hal/include/airec/sim/world.hpp"
  # Allowed: host includes firmware/app; firmware/app includes its sibling; everyone includes <array>.
  printf '#include <array>\n#include "app/leader_app.hpp"\n' >"$tmp/host/src/sim/ok.hpp"
  printf '#include "leader_app.hpp"\n' >"$tmp/firmware/app/ok.hpp"
  # One file per rule, plus filler so that the tree is large enough to be checked.
  local i
  for i in $(seq 1 25); do printf '#include <array>\n#include <cstdint>\n#include <span>\n#include <cmath>\n' \
    >"$tmp/common/include/airec/core/filler$i.hpp"; done
  printf '#include <array>\n#include "sim/leader_session.hpp"\n' >"$tmp/common/include/airec/core/bad_host.hpp"
  printf '#include "app/leader_app.hpp"\n' >"$tmp/hal/include/airec/hal/bad_fw.hpp"
  printf '#include "board.hpp"\n' >"$tmp/firmware/app/bad_board.hpp"
  printf '#include "leader_arm_table.hpp"\n' >"$tmp/firmware/app/bad_test_table.hpp"
  printf '#include "sim/leader_session.hpp"\n' >"$tmp/sim_hal/include/airec/sim/bad_host.hpp"
  printf '\n#include "boards/stm32g474/board.hpp"\n' >"$tmp/host/src/sim/bad_board.hpp"
  printf '#include "airec/sim/world.hpp"\n' >"$tmp/firmware/app/bad_sim.hpp"
  local out
  out=$(check_tree "$tmp")
  local want=(
    "common/include/airec/core/bad_host.hpp:2: #include \"sim/leader_session.hpp\""
    "hal/include/airec/hal/bad_fw.hpp:1: #include \"app/leader_app.hpp\""
    "firmware/app/bad_board.hpp:1: #include \"board.hpp\" is firmware/boards/stm32g474/board.hpp"
    "firmware/app/bad_test_table.hpp:1: #include \"leader_arm_table.hpp\""
    "sim_hal/include/airec/sim/bad_host.hpp:1: #include \"sim/leader_session.hpp\""
    "host/src/sim/bad_board.hpp:2: #include \"boards/stm32g474/board.hpp\""
    "firmware/app/bad_sim.hpp:1: #include \"airec/sim/world.hpp\"")
  local w
  for w in "${want[@]}"; do
    grep -qF "FAIL $w" <<<"$out" || { echo "SELF-TEST FAIL: not reported: $w"; status=1; }
  done
  local reported
  reported=$(grep -c '^FAIL ' <<<"$out")
  if [ "$reported" -ne ${#want[@]} ]; then
    echo "SELF-TEST FAIL: $reported reports, expected ${#want[@]}:"
    echo "$out"
    status=1
  fi
  [ $status = 0 ] && echo "self-test: all ${#want[@]} planted violations reported, the allowed includes not"
  return $status
}

if [ "${1:-}" = "--self-test" ]; then
  self_test
else
  [ -n "${1:-}" ] || { echo "usage: $0 REPO_ROOT | --self-test" >&2; exit 2; }
  check_tree "$(cd "$1" && pwd)"
fi
