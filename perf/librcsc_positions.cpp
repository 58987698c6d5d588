// Reads a formation file with librcsc's own parser; prints, for each ball "x y" on stdin, the
// eleven positions librcsc's formation gives (one line: 22 numbers).
#include <rcsc/formation/formation_parser.h>
#include <iostream>
#include <vector>
int main(int argc, char **argv) {
    rcsc::Formation::Ptr f = rcsc::FormationParser::parse(argv[1]);
    if (!f) { std::cerr << "librcsc refused " << argv[1] << std::endl; return 1; }
    for (int i = 1; i <= 11; ++i) std::cerr << f->roleName(i) << (i < 11 ? "," : "\n");
    double x, y;
    while (std::cin >> x >> y) {
        std::vector<rcsc::Vector2D> pos;
        f->getPositions(rcsc::Vector2D(x, y), pos);
        for (size_t i = 0; i < pos.size(); ++i) std::cout << pos[i].x << ' ' << pos[i].y << (i + 1 < pos.size() ? ' ' : '\n');
    }
    return 0;
}
