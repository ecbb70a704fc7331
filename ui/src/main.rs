fn main() {
    std::process::exit(caustics_editor::cli::main());
}
