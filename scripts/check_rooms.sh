#!/usr/bin/env bash
# Checks that the map of the rooms stays true (docs/architecture.md): for every room of
# CMakeLists.txt (shct_room(<room> DEPS ...)), the rooms its files include, its DEPS and
# its row of the table in docs/architecture.md ("may import") are the same set. Lists
# every disagreement and exits 1. Run by ctest (test `rooms`).
set -uo pipefail
cd "$(dirname "$0")/.."

# shct_room(...) calls on one line each (DEPS may continue over several lines).
calls="$(tr '\n' ' ' <CMakeLists.txt | grep -o 'shct_room([a-z_]* DEPS [^)]*)')"
rooms="$(grep -o 'shct_room([a-z_]*' <<<"$calls" | sed 's/shct_room(//')"
is_room() { grep -qx "$1" <<<"$rooms"; }

bad=0
for room in $rooms; do
  deps="$(grep -o "shct_room($room DEPS [^)]*)" <<<"$calls" | grep -o 'shct_[a-z_]*' |
    grep -v "^shct_room$" | sed 's/^shct_//' | sort -u)"
  included="$(cat "$room"/*.h "$room"/*.cc "$room"/*.cpp 2>/dev/null |
    sed -n 's/^#include "\([a-z_]*\)\/[^"]*".*/\1/p' | sort -u |
    while read -r r; do [[ $r != "$room" ]] && is_room "$r" && echo "$r"; done)"
  row="$(grep -m1 "^| \`$room/\` |" docs/architecture.md)"
  if [[ -z $row ]]; then
    echo "rooms: $room: no row in docs/architecture.md" >&2
    bad=1
    continue
  fi
  mapped="$(awk -F'|' '{print $(NF-1)}' <<<"$row" | tr ',' '\n' | sed 's/[ —]//g' |
    grep -v '^$' | sort -u)"
  if [[ $included != "$deps" ]]; then
    echo "rooms: $room includes [$(echo $included)], CMakeLists.txt DEPS [$(echo $deps)]" >&2
    bad=1
  fi
  if [[ $mapped != "$deps" ]]; then
    echo "rooms: $room: docs/architecture.md says [$(echo $mapped)], CMakeLists.txt DEPS [$(echo $deps)]" >&2
    bad=1
  fi
done
if ((bad)); then exit 1; fi
echo "rooms: $(wc -w <<<"$rooms") rooms, includes = DEPS = docs/architecture.md"
