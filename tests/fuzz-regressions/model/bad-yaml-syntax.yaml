components: [
