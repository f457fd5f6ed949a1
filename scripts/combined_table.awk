# Prints the COMBINED row of a `tnt eval --format csv` file as one table line:
# name (the tracker column, or -v name=...), then HOTA, IDF1 and MOTA x100 and IDSW.
# Used by scripts/ablations.sh and scripts/reference/peers.sh.
BEGIN { FS = "," }
NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
$2 == "COMBINED" {
  printf "%-36s %7.2f %7.2f %7.2f %6d\n", (name != "" ? name : $1), 100 * $col["HOTA"], 100 * $col["IDF1"], 100 * $col["MOTA"], $col["IDSW"]
}
