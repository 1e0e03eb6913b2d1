"""What the project's plot scripts share: matplotlib without a display, CSV files read into
columns (the header checked against what the tool writes), a figure saved and closed."""
import csv
import sys

try:
    import matplotlib
except ImportError:  # tjc-tools only recommends it
    sys.exit("the plot scripts need matplotlib (Debian: apt install python3-matplotlib)")

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (the scripts take plt from here)


def load_csv(path, columns):
    """The file's columns by name, as floats; exits naming the file when its header is not
    `columns` or it has no rows."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header != columns:
            sys.exit(f"{path}: unexpected columns {header}")
        cols = {name: [] for name in columns}
        for row in reader:
            for name, value in zip(columns, row):
                cols[name].append(float(value))
    if not cols[columns[0]]:
        sys.exit(f"{path}: no rows")
    return cols


def save(fig, path, dpi=100):
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
