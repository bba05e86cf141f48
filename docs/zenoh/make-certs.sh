#!/usr/bin/env sh
# Certificates for the secured Zenoh link (docs/zenoh-security.md): a private CA and the ground
# station's certificate for 127.0.0.1/localhost (add your laptop's address with GCS_SAN, e.g.
# GCS_SAN="IP:127.0.0.1,IP:10.0.0.5,DNS:localhost"). Writes into DIR (default ./certs).
set -eu
dir=${1:-certs}
san=${GCS_SAN:-IP:127.0.0.1,DNS:localhost}
mkdir -p "$dir"
cd "$dir"
curve="-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes"
openssl req -x509 $curve -days 30 -subj "/CN=wildfire incident CA" \
    -keyout ca.key -out ca.pem 2>/dev/null
openssl req $curve -subj "/CN=gcs" -keyout gcs.key -out gcs.csr 2>/dev/null
printf "subjectAltName=%s\nbasicConstraints=CA:FALSE\nkeyUsage=digitalSignature\nextendedKeyUsage=serverAuth\n" \
    "$san" > gcs.ext
openssl x509 -req -in gcs.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 30 \
    -extfile gcs.ext -out gcs.pem 2>/dev/null
rm -f gcs.csr gcs.ext ca.srl
chmod 600 ca.key gcs.key
echo "wrote $(pwd)/ca.pem, gcs.pem, gcs.key (keep ca.key offline)"
