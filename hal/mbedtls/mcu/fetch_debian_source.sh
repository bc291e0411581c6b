#!/bin/sh
# fetch_debian_source.sh PACKAGE VERSION DIR
# Unpacks Debian's source package PACKAGE=VERSION (patches applied) under DIR with apt-get
# source, using a private source list and private state, so the system's apt configuration is
# neither read for sources nor changed. Needs dpkg-dev (dpkg-source) and network to Debian.
set -eu
package=$1
version=$2
dir=$3
mkdir -p "$dir/apt/lists/partial" "$dir/apt/cache/archives/partial" "$dir/apt/parts"
. /etc/os-release
cat >"$dir/apt/sources.list" <<LIST
deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://deb.debian.org/debian ${VERSION_CODENAME:-bookworm} main
deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://deb.debian.org/debian-security ${VERSION_CODENAME:-bookworm}-security main
LIST
set -- -o Dir::Etc::SourceList="$dir/apt/sources.list" -o Dir::Etc::SourceParts="$dir/apt/parts" \
  -o Dir::State::Lists="$dir/apt/lists" -o Dir::Cache="$dir/apt/cache" -o Debug::NoLocking=1 \
  -o APT::Sandbox::User=root
apt-get "$@" -qq update
cd "$dir"
apt-get "$@" -qq source "$package=$version"
