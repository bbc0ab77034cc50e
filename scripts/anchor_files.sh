# Sourced by the scripts that run the Embree anchor's scenes (embree_compare.sh, one_ray_compare.sh,
# per_ray_cachegrind.sh): `file_of SCENE` prints the scene's file in $E/data, where
# scripts/embree_compare.sh puts them ($E is OUT/embree).
file_of() {
  case "$1" in
    bunny) echo "$E/data/bunny.obj" ;;
    sphere1m) echo "$E/data/sphere_1m.obj" ;;
    sphereflake) echo "$E/data/sphereflake4.txt" ;;
    *) echo "unknown scene $1" >&2; exit 1 ;;
  esac
}
